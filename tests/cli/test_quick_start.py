"""`fem --version`, `fem --help` and `fem info` import nothing heavy (issue 22, item 3).

Each command runs in a fresh interpreter; afterwards the modules it loaded are listed. numba
(the kernels, the compiled step), scipy, matplotlib and dask must not be among them; `fem info`
may load numpy and h5py, which it reads the file with. A run of the paper's building loads
neither numba's registries of typing and lowering implementations (it compiles nothing) nor the
parts of scipy it does not use."""

import json
import subprocess
import sys
import textwrap

import pytest

HEAVY = ("numba", "llvmlite", "scipy", "matplotlib", "dask", "distributed", "fem.jit",
         "fem.compiled_newton", "fem.model", "fem.script")

PROBE = textwrap.dedent("""
    import json, sys
    from fem.cli import main
    try:
        main(sys.argv[1:], prog_name="fem")
    except SystemExit as exc:
        code = exc.code
    print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
""")


def loaded(*args):
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True,
                         text=True, timeout=120)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    return report["code"], report["modules"], out.stdout


def heavy(modules):
    return [m for m in modules if m.split(".")[0] in HEAVY or m in HEAVY]


@pytest.fixture(scope="module")
def results_file(tmp_path_factory):
    from fem.integrators.load_control import LoadControl

    from fem import Linear, Model, StaticAnalysis
    from fem.expressions import disp
    from fem.results import ResultsWriter

    path = tmp_path_factory.mktemp("quick") / "run.h5"
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1000.0, 0.0)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=200.0, A=1e4, Iz=1e7)
    m.pattern("push", series=Linear()).load(2, fy=1.0)
    m.response("tip", disp(2, "uy"), units="mm")
    with ResultsWriter(path, m) as w:
        StaticAnalysis(m, LoadControl(0.5), recorders=[w]).analyze(2)
    return path


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["run", "--help"],
                                  ["study", "--help"]])
def test_version_and_help_load_nothing_heavy(args):
    code, modules, text = loaded(*args)
    assert code == 0, text
    assert heavy(modules) == []
    assert "numpy" not in modules and "h5py" not in modules


def test_info_loads_only_numpy_and_h5py_beside_the_package(results_file):
    code, modules, text = loaded("info", str(results_file))
    assert code == 0 and "complete" in text
    assert heavy(modules) == []


LOADED_KERNELS = textwrap.dedent("""
    import json, sys
    from numba.core.registry import CPUDispatcher
    from fem.script import run_script
    from fem.models import scripts
    run_script(f"{scripts.__path__[0]}/portal_pushover.py", sys.argv[1], {"steps": 2})
    loaded = sorted(f"{name}.{attr}" for name, module in list(sys.modules.items())
                    if name.startswith("fem.") for attr, value in vars(module).items()
                    if isinstance(value, CPUDispatcher) and value.signatures)
    print(json.dumps(loaded))
""")


RUN = textwrap.dedent("""
    import json, sys
    from fem.cli import main
    try:
        main(sys.argv[1:], prog_name="fem")
    except SystemExit as exc:
        assert not exc.code, exc.code
    print(json.dumps({"modules": sorted(sys.modules), "deferred": sorted(
        name for name, module in sys.modules.items() if type(module).__name__ == "_LazyModule")}))
""")
# numba's: modules that only the refresh of its registries imports, and the modules of the
# functions kernels inline (np.empty's, say), whose environments fem.jit stands in for
NOT_FOR_A_SMALL_RUN = ("scipy.linalg", "scipy.sparse.linalg", "scipy.sparse.csgraph", "kvxopt",
                       "threadpoolctl", "numba.np.linalg", "numba.np.npyimpl",
                       "numba.typed.typedlist", "numba.np.arrayobj", "numba.cpython.unicode",
                       "matplotlib", "dask")


def test_a_run_of_the_building_imports_only_what_it_uses(tmp_path):
    from fem.models import scripts

    args = ["run", f"{scripts.__path__[0]}/shear_building.py", "--set", "bearing=triple",
            "--set", "duration=0.02", "--out", str(tmp_path / "b.h5"), "-q"]
    cold = subprocess.run([sys.executable, "-c", RUN, *args], capture_output=True, text=True,
                          timeout=600)  # compiles into the cache on a first run
    assert cold.returncode == 0, cold.stderr
    out = subprocess.run([sys.executable, "-c", RUN, *args], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout.strip().splitlines()[-1])
    modules = report["modules"]
    assert "fem.compiled_newton" in modules  # the run did load its kernels
    assert [m for m in modules if m.startswith(NOT_FOR_A_SMALL_RUN)] == []
    assert report["deferred"] == ["numpy.f2py", "numpy.testing"]  # never run


def test_the_deferred_numpy_modules_work_when_used():
    """fem.scipy_sparse defers numpy.testing and numpy.f2py; a script that uses them gets them
    whole (in a fresh interpreter: the test process has them already)."""
    probe = textwrap.dedent("""
        import sys
        import fem.scipy_sparse
        import numpy as np
        assert type(sys.modules["numpy.testing"]).__name__ == "_LazyModule"
        from numpy.testing import assert_allclose
        assert_allclose(np.ones(2), [1.0, 1.0])
        import numpy.f2py as f2py
        assert callable(np.f2py.run_main) and np.f2py is f2py
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_a_run_loads_only_the_kernels_of_its_element_types(tmp_path):
    """The portal frame (elastic beams) calls the assembler's kernels, never a bearing's."""
    out = subprocess.run([sys.executable, "-c", LOADED_KERNELS, str(tmp_path / "p.h5")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert loaded, "no kernel was loaded at all"
    bearings = [k for k in loaded if k.split(".")[1] in ("elements", "materials")
                and any(w in k for w in ("triple_fp", "fp_link", "bouc_wen", "gap"))]
    assert bearings == [], loaded
