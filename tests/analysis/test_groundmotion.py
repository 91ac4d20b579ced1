"""AT2 reader, ground-motion records and uniform-excitation declarations."""

import hashlib

import numpy as np
import pytest
from fem.models.ground_motions import DATA, el_centro

from fem import Model, Sine
from fem.errors import ModelError
from fem.groundmotion import G_MM, GroundMotion, read_at2

SHA256 = {
    "I-ELC180.AT2": "edcd5353db8a9305227293142a3b8b8a7622b273f886c5e739dea451f0111063",
    "I-ELC270.AT2": "a1fe2dfd75e797879c9f1fcb5a4c4e3e8774aee250fbb7e3614349332d01a49e",
}


@pytest.mark.parametrize("name", sorted(SHA256))
def test_shipped_records_are_the_source_files(name):
    assert hashlib.sha256((DATA / name).read_bytes()).hexdigest() == SHA256[name]


@pytest.mark.parametrize("component, pga, index", [("180", 0.3128806, 215),
                                                   ("270", 0.2147565, 1148)])
def test_el_centro_matches_its_provenance_note(component, pga, index):
    gm = el_centro(component)
    assert gm.npts == 4000 and gm.dt == 0.01 and gm.units == "g"
    assert gm.pga == pytest.approx(pga, abs=1e-9)
    assert gm.pga_time == pytest.approx(index * 0.01)
    assert gm.values[index] < 0  # both peaks are negative values
    assert "EL CENTRO ARRAY #9" in gm.name and component in gm.name


def _write(tmp_path, line4, values, units_line="ACCELERATION TIME HISTORY IN UNITS OF G"):
    text = "\n".join(["PEER NGA STRONG MOTION DATABASE RECORD", "TEST, 1/1/2000, STA, 090",
                      units_line, line4])
    rows = [" ".join(f"{v: .7E}" for v in values[i:i + 5]) for i in range(0, len(values), 5)]
    path = tmp_path / "rec.AT2"
    path.write_text(text + "\n" + "\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("line4", ["NPTS=   7, DT=   .0050 SEC",  # NGA-West2 / older PEER
                                   "NPTS=  7, DT= .00500 SEC, SOMETHING ELSE",
                                   "    7    0.0050    NPTS, DT"])  # NGA-West1
def test_reader_formats(tmp_path, line4):
    values = np.linspace(-0.3, 0.3, 7)
    gm = read_at2(_write(tmp_path, line4, values))
    assert gm.npts == 7 and gm.dt == pytest.approx(0.005)
    np.testing.assert_allclose(gm.values, values, rtol=1e-7)


def test_reader_errors_name_the_file_and_problem(tmp_path):
    with pytest.raises(ModelError, match=r"NPTS=5 but the file holds 7 values"):
        read_at2(_write(tmp_path, "NPTS=  5, DT= .01 SEC", np.ones(7)))
    with pytest.raises(ModelError, match=r"rec.AT2: line 4 should give NPTS and DT"):
        read_at2(_write(tmp_path, "POINTS 7 STEP 0.01", np.ones(7)))
    with pytest.raises(ModelError, match=r"expects units of g"):
        read_at2(_write(tmp_path, "NPTS=  7, DT= .01 SEC", np.ones(7),
                        units_line="ACCELERATION IN UNITS OF CM/S/S"))
    path = _write(tmp_path, "NPTS=  7, DT= .01 SEC", np.ones(7))
    path.write_text(path.read_text().replace("1.0000000E+00", "1.0.0", 1))
    with pytest.raises(ModelError, match=r"line 5: '1.0.0' is not a number"):
        read_at2(path)
    with pytest.raises(ModelError, match=r"cannot read it"):
        read_at2(tmp_path / "missing.AT2")


def test_scaling_units_and_interpolation():
    gm = GroundMotion([0.0, 0.1, -0.2, 0.05], 0.01, name="t")
    mm = gm.scaled(2.15).in_model_units(G_MM)
    np.testing.assert_allclose(mm.values, gm.values * 2.15 * 9806.65)
    # analysis steps smaller than the record step: linear interpolation between samples
    assert mm(0.015) == pytest.approx(0.5 * (0.1 - 0.2) * 2.15 * 9806.65)
    assert mm(0.0025) == pytest.approx(0.25 * 0.1 * 2.15 * 9806.65)
    assert mm(0.5) == 0.0 and mm(-0.1) == 0.0  # zero after the record
    assert mm.derivative(0.015) == pytest.approx(-0.3 / 0.01 * 2.15 * 9806.65)
    with pytest.raises(ValueError, match="not in g"):
        mm.in_model_units(G_MM)


def test_uniform_excitation_declarations():
    m = Model(ndm=2)
    gm = el_centro("180")
    with pytest.raises(ModelError, match="is in g; give g="):
        m.uniform_excitation("x", gm)
    with pytest.raises(ModelError, match="direction 'z' does not exist in a 2D model"):
        m.uniform_excitation("z", gm, g=G_MM)
    with pytest.raises(ModelError, match="already in model units"):
        m.uniform_excitation("x", Sine(1.0), g=G_MM)
    exc = m.uniform_excitation("x", gm, g=G_MM, factor=2.15)
    assert exc.direction == 0
    assert float(exc.series(2.15)) == pytest.approx(-0.3128806 * 2.15 * G_MM)
    with pytest.raises(ModelError, match="along x is already declared"):
        m.uniform_excitation("x", gm, g=G_MM)


def test_ground_acceleration_kept_per_time_follows_new_excitations():
    """The domain keeps the last ground acceleration (asked for twice per step); an excitation
    declared afterwards at the same time must not be served the old value."""
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 0.0, 100.0)
    m.fix(1)
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.mass(2, 1.0)
    d = m.domain()
    m.uniform_excitation("x", Sine(1.0), factor=3.0)
    x_only = d.ground_acceleration_at(0.25)
    assert x_only == pytest.approx([3.0, 0.0], abs=1e-12)
    assert d.ground_acceleration_at(0.25) == pytest.approx(x_only, abs=0)
    m.uniform_excitation("y", Sine(1.0), factor=-2.0)
    assert d.ground_acceleration_at(0.25) == pytest.approx([3.0, -2.0], abs=1e-12)


def test_long_duration_record_is_the_source_file():
    """Chi-Chi CHY034 N (models/data/README.md): sha256, NPTS, DT and PGA as noted there."""
    path = DATA / "CHY034-N.AT2"
    assert hashlib.sha256(path.read_bytes()).hexdigest() == (
        "2e50d52f7a92be0a0bc1b44c403fc2500c82395216419556d76da1bc50beebf7")
    motion = read_at2(path)
    assert len(motion.values) == 49250 and motion.dt == 0.004
    assert np.min(motion.values) == pytest.approx(-0.3096959, abs=1e-7)
