"""``fem study``: run one script over many parameter sets (registered by fem/cli.py)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click

from fem.cli_errors import clean_errors

_out = click.option("--out", "-o", required=True,
                    type=click.Path(dir_okay=False, path_type=Path),
                    help="The study file (HDF5): every variant's run and the summary table.")
_workers = click.option("--workers", "-j", type=click.IntRange(min=1),
                        help="Local worker processes (default: the number of cores).")
_scheduler = click.option("--scheduler", metavar="ADDRESS",
                          help="Run on the Dask distributed scheduler at ADDRESS (e.g. "
                               "tcp://host:8786) instead of local processes; needs the "
                               "'cluster' extra.")
_resume = click.option("--resume", is_flag=True,
                       help="Keep the variants already complete in --out (or in the "
                            "--out.part of a study that did not finish); run the others.")
_json = click.option("--json", "as_json", is_flag=True,
                     help="Print the summary as JSON, one object per variant.")
_sets = click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE",
                     help="Override a parameter in every variant (repeat for several).")
_quiet = click.option("--quiet", "-q", is_flag=True, help="No progress bar.")
_timeout = click.option("--timeout", type=click.FloatRange(min=0, min_open=True),
                        metavar="SECONDS",
                        help="Stop a variant still running after SECONDS (local workers); "
                             "its status is then 'timeout'.")
GRID_LIMIT = 10_000  # variants a study runs without --yes


@click.group()
def study():
    """Run one input script over many parameter sets, on local cores or a Dask cluster."""


class _Bar:
    """One progress bar for the study (on stderr, when it is a terminal): variants done and
    failed."""

    def __init__(self, show: bool):
        self.show, self._bar, self._count = show, None, 0

    def __call__(self, done: int, failed: int, total: int) -> None:
        if not self.show:
            return
        if self._bar is None:
            self._bar = click.progressbar(length=total, label="study", file=sys.stderr,
                                          show_eta=True, item_show_func=lambda s: s)
            self._bar.__enter__()
        self._bar.update(done + failed - self._count, f"{done} done, {failed} failed")
        self._count = done + failed

    def close(self) -> None:
        if self._bar is not None:
            self._bar.__exit__(None, None, None)


def _reporter(bar: _Bar):
    """Print a line on stderr for a variant that did not complete, and, when there is no
    progress bar, for every finished variant."""
    def report(row) -> None:
        if row.status == "complete" and bar.show:
            return
        params = ", ".join(f"{k}={v!r}" for k, v in row.parameters.items())
        what = f"{row.status} in {row.runtime_s:.1f} s" + (f": {row.message}" if row.message
                                                            else "")
        click.echo(f"{chr(10) if bar.show else ''}variant {row.variant} ({params}): {what}",
                   err=True)
    return report


def _run(study_, out, workers, scheduler, resume, quiet, timeout=None):
    from fem.study.runner import run_study

    bar = _Bar(not quiet and sys.stderr.isatty())
    try:
        return run_study(study_, out, workers=workers, scheduler=scheduler, resume=resume,
                         progress=bar, report=_reporter(bar), timeout=timeout)
    finally:
        bar.close()


def _check_size(count: int, yes: bool, what: str) -> None:
    if count > GRID_LIMIT and not yes:
        raise click.UsageError(f"{what} {count:,} variants, more than {GRID_LIMIT:,}: give "
                               "--yes to run them all (each is a run and a group in --out)")


def _finite(x):
    return None if isinstance(x, float) and math.isnan(x) else x


def _finish(outcome) -> None:
    click.echo(f"{outcome.path}: study {outcome.status}"
               + (f" ({outcome.message})" if outcome.message else ""), err=True)
    if outcome.status != "complete":
        sys.exit(130 if outcome.status == "interrupted" else 1)


def _table(rows, columns) -> None:
    """Rows (dicts) as aligned text columns."""
    def cell(x):
        if isinstance(x, float):
            return "" if math.isnan(x) else f"{x:.6g}"
        return "" if x is None else str(x)
    cells = [[cell(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(columns)]
    for line in [list(columns), *cells]:
        click.echo("  ".join(f"{x:<{w}}" for x, w in zip(line, widths, strict=True)).rstrip())


def _study_options(command):
    """The options every study command takes (--set, --out, --workers, --scheduler,
    --resume, --json, --quiet, --debug), in that order."""
    for option in (clean_errors, _quiet, _json, _resume, _scheduler, _workers, _out, _sets):
        command = option(command)
    return command


@study.command("run")
@click.argument("script", type=click.Path(path_type=Path))
@click.option("--vary", "vary", multiple=True, metavar="NAME=V1,V2,...",
              help="Values of one parameter; several --vary make a grid (the last varies "
                   "fastest).")
@click.option("--variants", "variants_file", type=click.Path(dir_okay=False, path_type=Path),
              help="An explicit list instead of a grid: a JSON file holding a list of "
                   "{parameter: value} objects (or {name: {parameter: value}}).")
@click.option("--yes", "-y", is_flag=True,
              help=f"Run a study of more than {GRID_LIMIT:,} variants (refused without it).")
@_timeout
@_study_options
def run(script, vary, variants_file, yes, timeout, assignments, out, workers, scheduler, resume,
        as_json, quiet, debug):
    """Run SCRIPT once per variant, each in its own process, into one study file."""
    from fem.script import parse_assignments
    from fem.study.runner import Study
    from fem.study.variants import grid, parse_vary, read_variants

    if vary and variants_file:
        raise click.UsageError("give either --vary (a grid) or --variants (a list), not both")
    values = parse_vary(vary)
    count = math.prod(len(v) for v in values.values())
    _check_size(count, yes, "--vary makes a grid of")
    variants = read_variants(variants_file) if variants_file else grid(values)
    _check_size(len(variants), yes, f"--variants {variants_file} lists")
    outcome = _run(Study(script, variants, parse_assignments(assignments)), out, workers,
                   scheduler, resume, quiet, timeout)
    if as_json:
        click.echo(json.dumps([{"variant": r.variant, "parameters": r.parameters,
                                "status": r.status, "peaks": outcome.peaks.get(r.variant, {}),
                                "runtime_s": _finite(r.runtime_s), "message": r.message}
                               for r in outcome.rows], indent=2))
    else:
        names = list(dict.fromkeys(k for r in outcome.rows for k in r.values))
        _table([{"variant": r.variant, **r.parameters, "status": r.status,
                 "runtime_s": r.runtime_s, **r.values} for r in outcome.rows],
               ["variant", *dict.fromkeys(k for r in outcome.rows for k in r.parameters),
                "status", "runtime_s", *names])
    _finish(outcome)


@study.command("ngon")
@click.option("--gaps", default="4,8,16,32,64,circle", show_default=True,
              help="Restrainer models: numbers of gaps N (a regular N-gon) and 'circle'.")
@click.option("--scale", type=float, default=2.15, show_default=True,
              help="Scale factor of both El Centro components.")
@click.option("--dt", type=float, help="Time step (s; default: the script's).")
@click.option("--duration", type=float, help="Record duration (s; default: the script's).")
@click.option("--script", type=click.Path(path_type=Path),
              help="Another script with the parameters and named responses of "
                   "shear_building.py (default: models/scripts/shear_building.py).")
@_timeout
@_study_options
def ngon(gaps, scale, dt, duration, script, timeout, assignments, out, workers, scheduler,
         resume, as_json, quiet, debug):
    """The bidirectional building (models/scripts/shear_building.py, direction=xy) for each
    restrainer model: how far past its true capacity dbar an N-gon of gaps lets the slider go
    (overshoot_ratio), and what that does to the building's peaks."""
    from fem.script import parse_assignments
    from fem.study.ngon import COLUMNS, json_row, ngon_study, parse_gaps

    try:
        models = parse_gaps(gaps)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--gaps") from None
    fixed = {**parse_assignments(assignments), "scale": scale, "dt": dt, "duration": duration}
    study_ = ngon_study(models, **fixed) if script is None else ngon_study(
        models, script=script, **fixed)
    outcome = _run(study_, out, workers, scheduler, resume, quiet, timeout)
    rows = [json_row(r, outcome.peaks.get(r.variant, {})) for r in outcome.rows]
    if as_json:
        click.echo(json.dumps([{k: _finite(v) for k, v in r.items()} for r in rows],
                              indent=2))
    else:
        _table(rows, ["variant", "status", "overshoot_ratio", *COLUMNS, "runtime_s"])
    _finish(outcome)


@study.command("plot")
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--out", "-o", type=click.Path(dir_okay=False, path_type=Path),
              help="Figure of the summary (default: FILE with .png).")
@click.option("--trajectories", type=click.Path(dir_okay=False, path_type=Path),
              help="ngon studies: also a page of the plan trajectories of FP elements 2 and 3 "
                   "of bearing 1, one panel per variant, inside their restrainer (the paper's "
                   "Figure 10).")
@clean_errors
def plot(file, out, trajectories, debug):
    """Plot the study FILE: its summary values (peaks) against the varied parameters; for an
    ngon study, overshoot ratio and peak responses against N."""
    import fem.results
    from fem import plotting
    from fem.study import plots

    with fem.results.open(file) as res:
        if not hasattr(res, "rows"):
            raise click.UsageError(f"{file}: not a study file (`fem study`); `fem plot` plots "
                                   "a run")
        ngon = res.attrs.get("preset") == "ngon"
        if trajectories and not ngon:
            raise click.UsageError("--trajectories: only for the file of a `fem study ngon` "
                                   "study")
        figure = plots.ngon_summary(res.rows) if ngon else plots.study_summary(
            res.rows, res.attrs.get("title", ""))
        path = plotting.save(figure, out or Path(file).with_suffix(".png"))
        click.echo(f"wrote {path}")
        if trajectories:
            path = plotting.save(plots.ngon_trajectories(res), trajectories)
            click.echo(f"wrote {path}")
