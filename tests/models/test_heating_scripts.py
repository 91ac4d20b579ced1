"""`heating=True` in the scripts with the native element: the cyclic test from the command line
and the 3D building (short runs), each surface's temperature and friction recorded."""

from pathlib import Path

import h5py
import numpy as np
from click.testing import CliRunner

import fem.results
from fem.cli import main
from fem.script import run_script

SCRIPTS = Path(__file__).parents[2] / "models" / "scripts"


def test_cyclic_test_with_heating_from_the_command_line(tmp_path):
    """One cycle of 50 mm in 1 s (peak 314 mm/s): the surfaces warm, and their friction falls
    below its value at 20 C (k_T = 0.9997) as they do; the series model refuses heating."""
    out = tmp_path / "heat.h5"
    result = CliRunner().invoke(main, [
        "run", str(SCRIPTS / "cyclic_test.py"), "--set", "bearing=triple", "--set",
        "heating=True", "--set", "cycles=1", "--set", "period=1.0", "--set", "amplitude=50",
        "--set", "steps_per_cycle=200", "--out", str(out)])
    assert result.exit_code == 0, result.output
    with fem.results.open(out) as res:
        T = np.stack([res.element(1, "temperature", f"T{i}").values for i in range(1, 5)], 1)
        mu = np.stack([res.element(1, "friction", f"mu{i}").values for i in range(1, 5)], 1)
    assert T[-1, 0] > 21.0 and T[-1, 3] > 22.0  # the outer plates warmed
    hottest = np.argmax(T[:, 3])
    assert mu[hottest, 3] < 0.06 * 0.9997 - 5e-4  # surface 4's fast friction, lowered
    bad = CliRunner().invoke(main, ["run", str(SCRIPTS / "cyclic_test.py"), "--set",
                                    "heating=True", "--out", str(tmp_path / "bad.h5")])
    assert bad.exit_code != 0 and "heating" in bad.output and "triple" in bad.output


def test_building_with_heating_runs(tmp_path):
    """The 3D building on native bearings with heating, 1 s of El Centro x 2.15."""
    out = tmp_path / "building.h5"
    run_script(SCRIPTS / "shear_building.py", out, dict(bearing="triple", heating=True,
                                                       duration=1.0, dt=0.01))
    with h5py.File(out) as f:
        assert f.attrs["status"] == "complete"
        T = f["recorders/triple_fp/temperature"][:]  # (steps, bearings, surfaces)
    assert T.shape[1:] == (4, 4) and np.all(T >= 20.0) and np.all(T[-1, :, 0] > 20.0)


def test_one_bearing_building_with_heating_runs(tmp_path):
    """The 2D one-bearing building (`isolated_sdof.py`, bearing=triple) with heating: 2 s of El
    Centro x 2.15; the series model refuses it."""
    out = tmp_path / "sdof.h5"
    run_script(SCRIPTS / "isolated_sdof.py", out, dict(bearing="triple", heating=True,
                                                       duration=2.0, energy=False))
    with h5py.File(out) as f:
        assert f.attrs["status"] == "complete"
        T = f["recorders/triple_fp/temperature"][:, 0]
    assert np.all(T >= 20.0) and T[-1].max() > 20.0
    bad = run_script(SCRIPTS / "isolated_sdof.py", tmp_path / "bad.h5", dict(heating=True))
    assert bad.status == "failed" and "'heating' needs bearing='triple'" in bad.message
