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
    ngon study, overshoot ratio and peak responses against N; for a suite study, the scaled
    spectra, the peaks per bound and the fraction labelled limit or failed by scale."""
    import fem.results
    from fem import plotting
    from fem.study import plots

    with fem.results.open(file) as res:
        if not hasattr(res, "rows"):
            raise click.UsageError(f"{file}: not a study file (`fem study`); `fem plot` plots "
                                   "a run")
        preset = res.attrs.get("preset")
        if trajectories and preset != "ngon":
            raise click.UsageError("--trajectories: only for the file of a `fem study ngon` "
                                   "study")
        if preset == "suite":
            from fem.study.suite_plots import suite_figure

            figure = suite_figure(res)
        elif preset == "ngon":
            figure = plots.ngon_summary(res.rows)
        else:
            figure = plots.study_summary(res.rows, res.attrs.get("title", ""))
        path = plotting.save(figure, out or Path(file).with_suffix(".png"))
        click.echo(f"wrote {path}")
        if trajectories:
            path = plotting.save(plots.ngon_trajectories(res), trajectories)
            click.echo(f"wrote {path}")


@study.command("suite")
@click.argument("script", type=click.Path(path_type=Path))
@click.option("--suite", "suite_file", required=True,
              type=click.Path(dir_okay=False, path_type=Path),
              help='A suite file: a JSON list of {"name", "x", "y", "scale"} (paths relative '
                   "to it); models/data/suite.json is the bundled one.")
@click.option("--target", metavar="SMS,SM1,TL|FILE.csv",
              help="Target spectrum: the ASCE 7 two-parameter shape, or a CSV of period (s), "
                   "Sa (g). Without it each pair keeps its suite file's scale.")
@click.option("--period-range", "period_range", metavar="LO,HI|D=MM",
              help="Periods (s) the scaling matches over, sampled every 0.01 s; D=<mm>: 0.75 "
                   "to 1.25 times the paper bearing's effective period at that design "
                   "displacement. Required with --target.")
@click.option("--combine", type=click.Choice(["rotd100", "srss"]), default="rotd100",
              show_default=True, help="The spectrum of a pair that is scaled.")
@click.option("--bounds", metavar="NAME=FACTOR,...",
              help="Factors on every friction coefficient, e.g. lower=0.8,upper=1.3 "
                   "(nominal=1.0 is added unless a bound has factor 1).")
@click.option("--orientations", type=click.IntRange(1, 2), default=2, show_default=True,
              help="1: x along X; 2: also x and y swapped.")
@click.option("--scales", metavar="S1,S2,...",
              help="Multipliers of every pair's factor (an incremental dynamic analysis).")
@_study_options
def suite(script, suite_file, target, period_range, combine, bounds, orientations, scales,
          assignments, out, workers, scheduler, resume, as_json, quiet, debug):
    """Run SCRIPT for every pair of a record suite scaled to a target spectrum, in each
    orientation, at each bound (and scale), into one study file; label each run ok, limit
    or failed, and print the summary."""
    from fem.script import parse_assignments
    from fem.study import suite as suites

    entries = suites.read_suite(suite_file)
    if target and not period_range:
        raise click.UsageError("--target needs --period-range LO,HI (or D=<mm>)")
    lo, hi, how = suites.parse_period_range(period_range) if period_range else (
        None, None, "")
    goal = suites.parse_target(target) if target else None
    try:
        multipliers = [float(s) for s in scales.split(",")] if scales else None
    except ValueError:
        raise click.BadParameter(f"expected numbers, got {scales!r}",
                                 param_hint="--scales") from None
    if multipliers and not all(math.isfinite(s) and s > 0 for s in multipliers):
        raise click.BadParameter("scales must be positive", param_hint="--scales")
    if lo is None:
        lo, hi = 1.0, 1.0  # no range asked: the spectra at 1 s only, stored for reference
    scaling = suites.scale_suite(entries, goal, lo, hi, combine)
    if goal is not None:
        click.echo(f"period range {lo:g}-{hi:g} s ({how}); target {goal.text}; "
                   f"{combine} factors: " + ", ".join(f"{k} {v:.4g}"
                                                     for k, v in scaling.factors.items())
                   + f" (raised together by {scaling.raised:.4g})", err=True)
    study_ = suites.suite_study(script, entries, scaling, suites.parse_bounds(bounds),
                                orientations, multipliers, parse_assignments(assignments),
                                target=goal, period_range=(lo, hi, how), combine=combine)
    outcome = _run(study_, out, workers, scheduler, resume, quiet)
    _print_suite(outcome, as_json)
    _finish(outcome)


def _print_suite(outcome, as_json: bool) -> None:
    import fem.results
    from fem.study.summary import variant_labels

    with fem.results.open(outcome.path) as res:
        items = variant_labels(res)
    if as_json:
        click.echo(json.dumps([{"variant": it.name, "parameters": it.row.parameters,
                                "status": it.row.status,
                                "peaks": outcome.peaks.get(it.name, {}),
                                "runtime_s": _finite(it.row.runtime_s),
                                "message": it.row.message, "record": it.about["record"],
                                "bound": it.about["bound"],
                                "orientation": it.about["orientation"],
                                "scale_factor": it.about["scale_factor"], "label": it.label,
                                "label_reason": it.reason} for it in items], indent=2))
        return
    _table([{"variant": it.name, "record": it.about["record"],
             "orientation": it.about["orientation"], "bound": it.about["bound"],
             "scale_factor": it.about["scale_factor"], "status": it.row.status,
             "label": it.label, "runtime_s": it.row.runtime_s,
             "why": it.reason} for it in items],
           ["variant", "record", "orientation", "bound", "scale_factor", "status", "label",
            "runtime_s", "why"])
    click.echo("")
    _print_summary(outcome.path)


def _print_summary(path) -> None:
    import fem.results
    from fem.study.summary import fragility, governing, summarize

    with fem.results.open(path) as res:
        summary = summarize(res)
    rows = []
    for bound, per in summary.items():
        groups = [(None, per)] if "labels" in per else list(per.items())
        for scale, values in groups:
            labels = values["labels"]
            for name, v in values.items():
                if name == "labels":
                    continue
                rows.append({"bound": bound, "scale": scale, "response": name,
                             "mean": v["mean"], "max": v["max"], "runs": v["runs"]})
            rows.append({"bound": bound, "scale": scale, "response": "(labels)",
                         "mean": f"ok {labels['ok']}, limit {labels['limit']}, "
                                 f"failed {labels['failed']}"})
    columns = ["bound", *(["scale"] if any(r["scale"] for r in rows) else []), "response",
               "mean", "max", "runs"]
    _table(rows, columns)
    click.echo("")
    click.echo("governing bound (largest mean peak):")
    for name, (bound, scale, mean) in governing(summary).items():
        click.echo(f"  {name}: {bound}" + (f" at scale {scale}" if scale else "")
                   + f" ({mean:.6g})")
    for bound, per in fragility(summary).items():
        click.echo(f"fraction limit or failed, {bound}: " + ", ".join(
            f"scale {s} {f:.2f}" if f is not None else f"scale {s} -" for s, f in per.items()))


@study.command("summary")
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True,
              help='JSON: {bound: {response: {"mean", "max", "runs"}, "labels": {"ok", '
                   '"limit", "failed"}}}; with --scales keyed by bound, then scale.')
@clean_errors
def summary(file, as_json, debug):
    """Per bound (and scale) of the suite study FILE: mean and maximum peak of every named
    response over the runs, label counts, the governing bound, and the fraction of runs
    labelled limit or failed at each scale."""
    import fem.results
    from fem.study.summary import summarize

    if as_json:
        with fem.results.open(file) as res:
            if not hasattr(res, "rows"):
                raise click.UsageError(f"{file}: not a study file")
            click.echo(json.dumps(summarize(res), indent=2))
        return
    _print_summary(file)
