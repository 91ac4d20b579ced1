"""Every Python block of README.md and docs/*.md runs as written (issue 24, item 12), each page's
blocks in order in one namespace, in a folder holding the files they read; README's
`fem run ... a75.h5` command block runs line by line in a shell; README says to activate the
environment before its first bare `fem` command."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from fem import registry
from fem.cli import main
from fem.script import run_script

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^( *)```python\n(.*?)^\1```", re.S | re.M)


def python_blocks(page: Path) -> list[str]:
    """The ```python blocks of `page`, dedented by their fence's indentation."""
    out = []
    for indent, body in FENCE.findall(page.read_text(encoding="utf-8")):
        out.append("\n".join(line[len(indent):] for line in body.splitlines()))
    return out


def test_every_page_with_python_is_covered():
    assert {p.name for p in PAGES if python_blocks(p)} == {
        "README.md", "opensees.md", "plugins.md", "results.md", "scripts.md"}


@pytest.fixture
def files(tmp_path, monkeypatch):
    """A folder with the files the pages read: portal_pushover.h5 (`fem run
    models/scripts/portal_pushover.py`) and study.h5 (a two-variant `fem study run`)."""
    monkeypatch.chdir(tmp_path)
    assert run_script(ROOT / "models" / "scripts" / "portal_pushover.py").status == "complete"
    spring = ROOT / "tests" / "cli" / "scripts" / "spring_push.py"
    result = CliRunner().invoke(main, ["study", "run", str(spring), "--vary", "steps=5,6",
                                       "--out", "study.h5", "-q", "-j", "1"])
    assert result.exit_code == 0, result.output
    return tmp_path


@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)], ids=lambda p: p.name)
def test_python_blocks_run_as_written(page, files, monkeypatch, capsys):
    monkeypatch.setattr(registry, "_types", dict(registry._types))  # plugins.md registers
    namespace = {"__name__": f"doc_{page.stem}"}
    for block in python_blocks(page):
        exec(compile(block, str(page), "exec"), namespace)
    if page.name == "README.md":  # the quick start prints P L^3 / (3 E I) = 4.5 mm first
        assert float(capsys.readouterr().out.split()[0]) == pytest.approx(4.5, rel=1e-9)
        assert len(namespace["model"].elements) > 1


def test_the_script_of_docs_scripts_md_runs(tmp_path):
    """The template of "What a script defines", as a script: the column's tip moves
    P L^3 / (3 E I) = 50 * 3000^3 / (3 * 200 * 1e8) = 22.5 mm."""
    script = tmp_path / "template.py"
    script.write_text(python_blocks(ROOT / "docs" / "scripts.md")[0], encoding="utf-8")
    result = run_script(script, tmp_path / "t.h5", {"steps": 10})
    assert result.status == "complete", result.message
    import fem.results
    with fem.results.open(result.path) as res:
        assert res.rows == 10
        assert res.response("roof_drift").values[-1] == pytest.approx(22.5, rel=1e-9)


def test_readme_activates_the_environment_before_bare_fem_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    first_bare = re.search(r"^    fem ", text, re.M).start()
    assert text.find("source .venv/bin/activate") < first_bare


def test_readme_cyclic_test_commands_run_in_a_shell(tmp_path):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"((?:^    .*\n)*^    fem run models/scripts/cyclic_test.py .*a75\.h5\n"
                      r"(?:^    .*\n)*)", text, re.M).group(1)
    lines = [line[4:] for line in block.splitlines()]
    assert lines[0] == "source .venv/bin/activate"  # stands for the PATH given below
    (tmp_path / "models").symlink_to(ROOT / "models")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}"
                                 f"{os.environ.get('PATH', '')}"}
    for line in lines[1:]:
        done = subprocess.run(line, shell=True, cwd=tmp_path, env=env, capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, (line, done.stderr)
    assert (tmp_path / "a75.h5").is_file() and (tmp_path / "loop.png").is_file()
    assert list((tmp_path / "a75").glob("*.csv"))
