"""The runs of models/scripts that more than one test module checks (the El Centro runs of the
paper's building: tests/cli/test_cli.py's demo, tests/models/test_shear_building.py and
test_shear_building_ode.py), each made once per test process - once per pytest-xdist worker,
which runs a test file whole."""

from __future__ import annotations

from pathlib import Path

import pytest

from fem.script import run_script

SCRIPTS = Path(__file__).resolve().parents[1] / "models" / "scripts"


class ScriptRuns:
    """``runs(script, **params)``: the results file of models/scripts/`script` run with
    `params`, run on the first call; `add` stores a file made elsewhere (by `fem demo`, say)
    for the same script and parameters."""

    def __init__(self, folder: Path):
        self.folder, self.paths = folder, {}

    @staticmethod
    def _key(script: str, params: dict) -> tuple:
        return script, tuple(sorted(params.items()))

    def add(self, script: str, params: dict, path) -> None:
        self.paths[self._key(script, params)] = Path(path)

    def __call__(self, script: str, **params) -> Path:
        key = self._key(script, params)
        if key not in self.paths:
            name = "-".join([script.removesuffix(".py"), *(f"{k}{v}" for k, v in key[1])])
            result = run_script(SCRIPTS / script, self.folder / f"{name}.h5", params)
            assert result.status == "complete", result.message
            self.paths[key] = result.path
        return self.paths[key]


@pytest.fixture(scope="session")
def script_runs(tmp_path_factory) -> ScriptRuns:
    return ScriptRuns(tmp_path_factory.mktemp("script_runs"))
