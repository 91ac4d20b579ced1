"""Fixtures of the fem.opensees tests: real OpenSees (openseespy) and a script runner."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "opensees"
_IMPORT = re.compile(r"^(from|import)\s+openseespy\.opensees\b", re.MULTILINE)


@pytest.fixture(scope="session")
def openseespy():
    """`openseespy.opensees`, loaded as bench/opensees_building.py loads it; the test is
    skipped, saying why, where it cannot be imported (the `test` extra installs it)."""
    from bench.opensees_building import OpenSeesMissing, import_opensees

    try:
        return import_opensees()
    except OpenSeesMissing as exc:
        pytest.skip(f"real OpenSees not available: {exc}")


def script_source(name: str, module: str) -> str:
    """The example `name` (tests/data/opensees) with its openseespy import pointing at
    `module` ("openseespy.opensees" or "fem.opensees"); a script without an import line (run
    by openseespy's own test runner) gets ``from module import *`` first."""
    text = (DATA / name).read_text()
    if not _IMPORT.search(text):
        return f"from {module} import *\n" + text
    return text.replace("openseespy.opensees", module)


def _run_example(name: str, module: str, folder: Path) -> dict:
    """Run the example in `folder` under `module`; its global names afterwards."""

    namespace = {"__name__": "__main__"}
    here = os.getcwd()
    os.chdir(folder)
    try:
        exec(compile(script_source(name, module), name, "exec"), namespace)
    finally:
        os.chdir(here)
    return namespace


@pytest.fixture
def run_example():
    """``run_example(name, module, folder)``: run an example script of tests/data/opensees in
    `folder` under `module` ("openseespy.opensees" or "fem.opensees"); returns its globals."""
    return _run_example
