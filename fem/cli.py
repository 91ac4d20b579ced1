"""The ``fem`` command line (click): a thin layer over the scripting API.

Errors print one line (``error: ...``) on stderr and exit with status 1 (130 for an interrupted
run); ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import atexit
import json
import logging
import os
import sys
import threading
import traceback
from pathlib import Path

import click

from fem._version import __version__
from fem.cli_errors import clean_errors


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="fem")
def main():
    """fem: response-history analysis of structures on triple friction pendulum bearings."""
    logging.basicConfig(level=logging.WARNING, format="warning: %(message)s")


@main.command()
@click.option("--out", "-o", type=click.Path(dir_okay=False, path_type=Path),
              default=Path("demo.h5"), show_default=True, help="Results file.")
@click.option("--check", is_flag=True,
              help="Also run the independent ODE integration (shear_building_ode.py, results "
                   "in OUT with _ode) and print its column; exit with status 1 unless every "
                   "peak is within 3 % of it and (along one axis) within its tolerance of the "
                   "paper's direct integration (3 % displacement, 5 % acceleration and drift).")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE",
              help="Override a parameter of models/scripts/shear_building.py (e.g. "
                   "direction=xy, dt=0.002); those the ODE script has pass on to it.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar.")
@clean_errors
def demo(out, check, assignments, quiet, debug):
    """The paper's isolated shear building under El Centro 180 x 2.15; peaks beside the paper's.

    Runs models/scripts/shear_building.py: the 3D frame on four triple FP bearings (Figure 4
    assemblies), along X by default (--set direction=xy: 180 along X and 270 along Y, octagon
    of gaps). models/scripts/isolated_sdof.py is the fast 2D reduction for one axis.
    """
    from fem.models import scripts
    from fem.models.paper import comparison, resultant_comparison
    from fem.script import load_script

    folder = Path(scripts.__file__).parent
    result = _run_script(folder / "shear_building.py", out, assignments, quiet, debug)
    peaks, params = _peaks(result.path)
    ode = None
    if check:
        ode_script = folder / "shear_building_ode.py"
        accepted = load_script(ode_script).parameters
        passed = [a for a in assignments if a.partition("=")[0].strip() in accepted]
        ode_out = Path(out).with_name(Path(out).stem + "_ode.h5")
        ode, _ = _peaks(_run_script(ode_script, ode_out, passed, quiet, debug).path)
    direction = params.get("direction", "x")
    click.echo("Fenz & Constantinou (2008) shear building on four triple FP bearings, El Centro "
               f"{'180 (X) and 270 (Y)' if direction == 'xy' else '180 along ' + direction.upper()}"
               f" x {params.get('scale', 2.15):g} (dt = {params.get('dt'):g} s; results in "
               f"{result.path})")
    axis = "x" if direction == "xy" else direction
    lines, ok = comparison(_along(peaks, axis), ode and _along(ode, axis), paper=direction != "xy")
    if direction == "xy":
        click.echo("X components (the paper's peaks are for X alone):")
    for line in lines:
        click.echo(line)
    if direction == "xy":
        more, ok_resultants = resultant_comparison(peaks, ode)
        ok &= ok_resultants
        for line in more:
            click.echo(line)
    if check and not ok:
        click.echo("error: --check: a peak is outside its tolerance of the paper's direct "
                   "integration or of the ODE integration", err=True)
        sys.exit(1)


def _peaks(path):
    with _open(path) as res:
        return {name: p.value for name, p in res.peaks().items()}, res.parameters


def _along(peaks: dict, axis: str) -> dict:
    """`peaks` with the components along `axis` under the _x names the paper's table uses."""
    return {name[:-2] + "_x" if name.endswith("_" + axis) else name: value
            for name, value in peaks.items() if not name.endswith("_x") or axis == "x"}


class _ProgressBar:
    """One click progress bar per analysis stage, on stderr."""

    STEPS = 1000

    def __init__(self):
        self._bar, self._done = None, 0

    def start(self, stage: str) -> None:
        self._bar = click.progressbar(length=self.STEPS, label=stage, file=sys.stderr,
                                      show_eta=True, show_percent=True)
        self._bar.__enter__()
        self._done = 0

    def update(self, fraction: float) -> None:
        done = int(round(min(max(fraction, 0.0), 1.0) * self.STEPS))
        if self._bar is not None and done > self._done:
            self._bar.update(done - self._done)
            self._done = done

    def finish(self) -> None:
        if self._bar is not None:
            self._bar.__exit__(None, None, None)
            self._bar = None


@main.command()
@click.argument("script", type=click.Path(path_type=Path))
@click.option("--out", "-o", type=click.Path(dir_okay=False),  # a str: '' stays '' (refused)
              help="Results file (default: the script's name with .h5, here).")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE",
              help="Override a parameter of the script; VALUE is a Python literal or a bare "
                   "word (a string). Repeat for several.")
@click.option("--quiet", "-q", is_flag=True,
              help="No progress bar (there is none either when stderr is not a terminal).")
@click.option("--opensees", is_flag=True,
              help="Run SCRIPT as an openseespy script under fem.opensees (the default for a "
                   "script that imports openseespy).")
@clean_errors
def run(script, out, assignments, quiet, opensees, debug):
    """Run the input script SCRIPT and write its results to an HDF5 file."""
    result = _run_script(script, out, assignments, quiet, debug, opensees=opensees)
    click.echo(f"{result.path}: complete, {result.rows} steps")
    _exit_past_threads(result, 0)


def _exit_past_threads(result, status: int) -> None:
    """Exit with `status` now if the script of `result` left threads running (which Python
    would wait for at exit, for ever): the results file is closed; say so on stderr."""
    if any(t.is_alive() for t in result.threads):
        click.echo("warning: the script left threads running; fem exits without waiting for "
                   "them", err=True)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)


def _run_script(script, out, assignments, quiet: bool, debug: bool, opensees: bool = False):
    """Run `script` with a progress bar; return its `RunResult` when it completed, else print
    one error line (the traceback with `debug`) and exit (130 if interrupted, else 1)."""
    from fem.script import parse_assignments, run_script

    show = not quiet and sys.stderr.isatty()
    result = run_script(script, out, parse_assignments(assignments),
                        progress=_ProgressBar() if show else None, opensees=opensees)
    if result.status == "complete":
        return result
    if debug and result.exception is not None:
        traceback.print_exception(result.exception, file=sys.stderr)
    if result.saved:
        where = f"{result.rows} steps saved in {result.path}"
        if result.path.suffix == ".part":
            where += f" ({result.path.with_suffix('')} holds a complete run: left as it was)"
    else:
        where = "no results file written" + (f" ({result.path} left as it was)"
                                             if result.path.exists() else "")
    click.echo(f"error: run {result.status}: {' '.join(result.message.split())}; {where}",
               err=True)
    status = 130 if result.status == "interrupted" else 1
    _exit_past_threads(result, status)
    sys.exit(status)


def _open(path, warn: bool = False):
    """The results file `path`; with `warn`, a warning line on stderr unless it is complete."""
    import fem.results

    res = fem.results.open(path)
    reason = res.incomplete_reason() if warn else None
    if reason:
        click.echo(f"warning: {res.path} is not a complete run: {reason}; what follows is "
                   "from the steps it holds", err=True)
    return res


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@clean_errors
def info(file, debug):
    """Summarize the results file FILE: status, run, steps, responses, recorders."""
    with _open(file) as res:
        click.echo(res.summary())


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True,
              help='JSON: {name: {"value": v, "time": t, "units": u}}, plus "@file": '
                   '{"path", "status", "complete", "truncated", "message"}.')
@clean_errors
def peaks(file, as_json, debug):
    """Peak (signed value of max |x|, and its time) of every named response in FILE."""
    with _open(file, warn=True) as res:
        found = res.peaks()
        about = {"path": str(res.path), "status": res.status, "complete": res.complete,
                 "truncated": res.truncated, "message": res.message}
    if as_json:  # "@file" cannot be a response name (fem.responses.SAFE_NAME)
        click.echo(json.dumps({**{n: p.as_dict() for n, p in found.items()},
                               "@file": about}, indent=2))
        return
    if not found:
        click.echo("no named responses")
    width = max((len(n) for n in found), default=0)
    for name, p in found.items():
        if p.value is None:
            click.echo(f"{name:<{width}}  (no values)")
        else:
            click.echo(f"{name:<{width}}  {p.value:>14.6g} {p.units:<6} at time {p.time:g}")


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@click.argument("series", nargs=-1)
@click.option("--hysteresis", "loops", nargs=2, multiple=True,
              metavar="DEFORMATION FORCE", help="A loop of FORCE against DEFORMATION (series).")
@click.option("--trajectory", "trajectories", nargs=2, multiple=True, metavar="X Y",
              help="A plan trajectory: series Y against series X, equal scales.")
@click.option("--out", "-o", type=click.Path(dir_okay=False, path_type=Path),
              help="Figure file, .png, .pdf or .svg (default: FILE with .png).")
@click.option("--title", help="Figure title.")
@clean_errors
def plot(file, series, loops, trajectories, out, title, debug):
    """Plot time histories of SERIES, hysteresis loops and plan trajectories from FILE, one
    panel each. With nothing asked: the main named responses (at most six, in the order the
    script declared them, leaving out round-off such as the Y components of a run along X),
    titled by the script.

    A SERIES is a named response (roof_drift) or RECORDER/QUANTITY/TAG[/COMPONENT]
    (nodes/displacement/3/ux); `fem info FILE` lists them.
    """
    from fem import plotting

    with _open(file, warn=True) as res:
        if not (series or loops or trajectories):
            series, left = plotting.main_responses(res.peaks())
            if not series and not res.rows:
                raise plotting.PlotError(f"{res.path}: no recorded steps to plot")
            if left:
                click.echo(f"note: plotted {len(series)} of the {len(series) + len(left)} "
                           f"responses; not plotted: {', '.join(left)} (name them: fem plot "
                           "FILE NAME ...)", err=True)
            title = title or res.attrs.get("title") or Path(res.attrs.get("script", file)).name
        histories = [res.series(s) for s in series]
        loop_data = [(res.series(x), res.series(y)) for x, y in loops]
        orbit_data = [(res.series(x), res.series(y)) for x, y in trajectories]
        units = [u.strip() for u in str(res.attrs.get("units", "")).split(",")]
        time_units = units[2] if len(units) == 3 else ""
    fig = plotting.figure(histories, loop_data, orbit_data, title=title, time_units=time_units)
    path = plotting.save(fig, out or Path(file).with_suffix(".png"))
    click.echo(f"wrote {path}")


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--csv", "folder", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder to write the CSV files into (created if needed).")
@clean_errors
def export(file, folder, debug):
    """Export FILE to CSV files: stages, steps, named responses, one per recorded quantity (a
    study file: summary.csv and those of every variant in variants/<name>/)."""
    from fem.results.export import export_csv

    with _open(file, warn=True) as res:
        written = export_csv(res, folder)
    click.echo(f"wrote {len(written)} CSV files to {folder}")


@main.command()
@click.argument("records", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--damping", default=0.05, show_default=True, type=float,
              help="Fraction of critical damping.")
@click.option("--periods", metavar="T1,T2,...",
              help="Periods in s (default: 0.05 to 0.95 every 0.05, then 1 to 6 every 0.1).")
@click.option("--json", "as_json", is_flag=True,
              help='JSON: {"periods_s", "damping", "psa_g": {stem: [...]}}, with two records '
                   'also "rotd100_g" and "srss_g".')
@click.option("--plot", "plot_file", type=click.Path(dir_okay=False, path_type=Path),
              help="Also draw the spectra into this figure file (.png, .pdf, .svg).")
@clean_errors
def spectrum(records, damping, periods, as_json, plot_file, debug):
    """Pseudo-acceleration spectra (g) of one PEER AT2 record, or of two horizontal components
    of one station (then also RotD100 and SRSS): exact for a record linear between samples
    (Nigam & Jennings 1969), the free vibration after the record's end included."""
    from fem import plotting
    from fem.groundmotion import read_at2
    from fem.spectrum import SpectrumError, parse_periods, spectra, spectra_figure

    if len(records) > 2:
        raise SpectrumError(f"give one or two records, got {len(records)}")
    motions = [read_at2(r) for r in records]
    result = spectra(motions, parse_periods(periods), damping, names=[r.stem for r in records])
    if plot_file is not None:
        path = plotting.save(spectra_figure(result, ", ".join(r.name for r in records)),
                             plot_file)
        click.echo(f"wrote {path}", err=as_json)
    if as_json:
        click.echo(json.dumps(result.to_json(), indent=2))
        return
    names = list(result.psa) + (["RotD100", "SRSS"] if result.rotd100 is not None else [])
    columns = list(result.psa.values()) + ([result.rotd100, result.srss]
                                           if result.rotd100 is not None else [])
    width = max(12, *(len(n) for n in names))
    click.echo(f"Sa (g), {100 * damping:g} % damping")
    click.echo(f"{'T (s)':>8}" + "".join(f"  {n:>{width}}" for n in names))
    for i, T in enumerate(result.periods):
        click.echo(f"{T:>8.3f}" + "".join(f"  {c[i]:>{width}.5f}" for c in columns))


from fem.study.cli import study  # noqa: E402  (the `fem study` group, defined in its own module)

main.add_command(study)


@main.command("compile")
@clean_errors
def compile_kernels(debug):
    """Compile every element kernel and Newton step the shipped scripts use, into the kernel
    cache, once (e.g. in a Docker build, or before a study): later runs load them."""
    from fem.precompile import compile_shipped

    compile_shipped(echo=click.echo)


def console() -> None:
    """The ``fem`` command (the console script; tests call `main`). It ends without the
    interpreter's teardown, which frees every object and module one at a time: 0.1 s of CPU once
    numba and scipy are loaded, about a thousand steps of the paper's building. Exit
    handlers run and the streams are flushed first, so nothing is lost; with another thread
    alive it exits the usual way, which waits for it."""
    try:
        main()
    except SystemExit as stop:
        code = stop.code
    else:
        code = 0
    if threading.active_count() > 1:
        sys.exit(code)
    if not isinstance(code, int):  # sys.exit's rules: None is success, anything else printed
        if code is not None:
            print(code, file=sys.stderr)
        code = 0 if code is None else 1
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (fem ... | head): nothing more to say
            pass
    os._exit(code)
