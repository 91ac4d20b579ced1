"""The paper's building in 3D on four Figure 4 assemblies (`models/scripts/shear_building.py`):
fixed-base period, gravity per bearing, equality with the one-bearing 2D reduction along X, the
same peaks along X and Y (the building is square), and the octagon bounding FP elements 2 and 3
in the bidirectional run. Runs use the first 6.5 s of El Centro (every peak of the full record
falls at 6.1 s); the run along X is the one the demo and the ODE tests check as well
(tests/conftest.py: made once)."""

from pathlib import Path

import numpy as np
import pytest
from fem.models.buildings import STORY_HEIGHT, add_superstructure
from fem.models.figures import building_figures
from fem.models.isolated_building import BEARING_HEIGHT, build_isolated_building, ngon_radius

import fem.results
from fem import Model, modal_analysis
from fem.script import run_script
from fem.transient import static_gravity

SCRIPTS = Path(__file__).parents[2] / "models" / "scripts"
WINDOW = 6.5  # s
PEAKS = ("isolator_displacement_x", "roof_acceleration_x", "drift_x", "isolator_force_ratio_x",
         "fp2_displacement_x", "fp3_displacement_x")


def run(script, folder, **params):
    result = run_script(SCRIPTS / script, folder / f"{script}-{len(list(folder.iterdir()))}.h5",
                        {"duration": WINDOW, **params})
    assert result.status == "complete", result.message
    return result.path


def peaks_of(path):
    with fem.results.open(path) as res:
        return {name: p.value for name, p in res.peaks().items()}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("shear_building")


@pytest.fixture(scope="module")
def along_x(script_runs):
    return script_runs("shear_building.py", duration=WINDOW)


def test_fixed_base_period_of_the_superstructure_at_its_height():
    """Spec section 7: 0.20 s in X and Y, the frame as the isolated model places it."""
    m = Model(ndm=3)
    add_superstructure(m, z0=BEARING_HEIGHT, fixed_base=True)
    assert modal_analysis(m, 2).periods == pytest.approx([0.200, 0.200], rel=1e-3)


def test_gravity_leaves_50_kN_on_each_bearing():
    building = build_isolated_building()
    static_gravity(building.model, steps=1, patterns=["gravity"])
    reactions = [building.model.node_reaction(g, "uz") for g in building.ground]
    assert reactions == pytest.approx([50.0] * 4, rel=0.01)
    assert sum(reactions) == pytest.approx(200.0, rel=1e-9)
    base, roof = building.frame.base_master, building.frame.roof_master
    assert building.model.nodes[roof][2] - building.model.nodes[base][2] == STORY_HEIGHT


def test_along_x_equals_the_one_bearing_model(folder, along_x):
    """For motion along a principal axis the symmetric building is four copies of one bearing
    with its quarter: the 3D model agrees with isolated_sdof.py within 0.5 % (achieved 0.1 %:
    the bearings' axial forces change with overturning, the restrainer stiffness does not)."""
    reduced = peaks_of(run("isolated_sdof.py", folder))
    full = peaks_of(along_x)
    for name in PEAKS:
        assert full[name] == pytest.approx(reduced[name], rel=0.005), name
        assert full[name] == pytest.approx(reduced[name], rel=0.002), name  # regression
    assert abs(full["isolator_displacement_y"]) < 1e-9
    assert full["isolator_displacement"] == pytest.approx(abs(full["isolator_displacement_x"]))


def test_overturning_moves_load_between_bearings(along_x):
    """Roof inertia along X loads bearings 2-3 (x = 11 m) and unloads 1-4, antisymmetrically."""
    with fem.results.open(along_x) as res:
        n = np.array([res.series(f"bearing_axial_force_{i}").values for i in range(1, 5)])
    assert n.sum(axis=0) == pytest.approx(200.0, rel=1e-6)
    assert n[1] == pytest.approx(n[2], abs=1e-6)
    assert n[0] == pytest.approx(n[3], abs=1e-6)
    assert (n[1] - 50.0) == pytest.approx(50.0 - n[0], abs=1e-3)
    assert 10.0 < np.max(np.abs(n[1] - 50.0)) < 25.0


def test_same_record_along_y_gives_the_same_peaks(folder, along_x):
    x, y = peaks_of(along_x), peaks_of(run("shear_building.py", folder, direction="y"))
    for name in PEAKS:
        assert y[name.replace("_x", "_y")] == pytest.approx(x[name], rel=1e-6), name
    assert abs(y["isolator_displacement_x"]) < 1e-9


def test_octagon_bounds_fp_elements_2_and_3_in_the_bidirectional_run(folder):
    """gaps=8 (the paper's octagon): the plan trajectories of FP elements 2 and 3 stay inside
    the octagon whose inscribed circle has radius dbar, up to the contact penetration (largest
    restrainer force / its stiffness, at most the bearing shear / 250 kN/mm), and go beyond the
    inscribed circle (the octagon's corners are reached: up to sec(pi/8) dbar)."""
    path = run("shear_building.py", folder, direction="xy", gaps=8)
    dbar = build_isolated_building(gaps=8).bearings[0].dbar  # 64 x 382 / 435 = 56.2 mm
    with fem.results.open(path) as res:
        shear = np.max(np.abs(res.series("base_shear_ratio").values)) * 50.0
        for k in (2, 3):
            x = res.series(f"fp{k}_displacement_x").values
            y = res.series(f"fp{k}_displacement_y").values
            r, boundary = np.hypot(x, y), ngon_radius(np.arctan2(y, x), 8, dbar, 0.0)
            penetration = shear / 250.0
            assert np.max(r - boundary) < penetration, k
            assert np.max(r - boundary) > 0.0, k  # it touches the octagon
            assert np.max(r) > 1.05 * dbar, k
    written = building_figures(path, folder / "xy")
    assert [Path(w).name for w in written] == ["xy_hysteresis.png", "xy_histories.png",
                                               "xy_trajectories.png"]
    assert all(Path(w).stat().st_size > 10_000 for w in written)


def test_the_papers_10_s_gravity_ramp_also_leaves_50_kN_on_each_bearing():
    """gravity="ramp": the weights over 10 s in a transient analysis (spec section 7), then
    held; the slow rise excites no vertical vibration to speak of."""
    from fem.models.scripts.shear_building import apply_gravity

    building = build_isolated_building()
    apply_gravity(building, "ramp", dt=0.02, alpha=-0.1)
    model = building.model
    assert model.domain().committed.time == 0.0
    reactions = [model.node_reaction(g, "uz") for g in building.ground]
    assert reactions == pytest.approx([50.0] * 4, rel=0.01)
    assert sum(reactions) == pytest.approx(200.0, rel=1e-3)


def test_native_triple_fp_bearings_hold_fp_elements_2_and_3_on_their_circle(folder):
    """bearing="triple": the native element under each column (its restrainers are exact
    circles); over the first 3 s bidirectional, FP elements 2 and 3 (read as series-model
    equivalents) reach their capacity dbar and stay on the circle up to the penetration."""
    path = run("shear_building.py", folder, direction="xy", bearing="triple", duration=3.0)
    dbar = build_isolated_building(bearing="triple").bearings[0].dbar
    with fem.results.open(path) as res:
        for k in (2, 3):
            r = np.abs(res.series(f"fp{k}_displacement").values)
            assert 0.99 * dbar < r.max() < 1.005 * dbar, k
