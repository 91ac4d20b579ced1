"""``fem spectrum``: pseudo-acceleration response spectra of PEER records (registered by
fem/cli.py; the computation is `fem.spectrum`)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from fem.cli_errors import clean_errors


def parse_periods(text: str | None):
    """``"0.5,1,2"`` -> [0.5, 1.0, 2.0]; None: `fem.spectrum.DEFAULT_PERIODS`."""
    from fem.spectrum import DEFAULT_PERIODS, SpectrumError

    if text is None:
        return list(DEFAULT_PERIODS)
    try:
        return [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise SpectrumError(f"--periods expects T1,T2,... in s, got {text!r}") from None


def spectra_figure(result, title: str = ""):
    """Sa against T: each record, and RotD100 and SRSS of a pair."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.subplots()
    for name, values in result.psa.items():
        ax.plot(result.periods, values, lw=1.0, label=name)
    if result.rotd100 is not None:
        ax.plot(result.periods, result.rotd100, "k-", lw=1.6, label="RotD100")
        ax.plot(result.periods, result.srss, "k--", lw=1.2, label="SRSS")
    ax.set_xlabel("period T (s)")
    ax.set_ylabel(f"pseudo-acceleration Sa (g), {100 * result.damping:g} % damping")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title, fontsize="medium")
    return fig


@click.command()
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
    from fem.spectrum import SpectrumError, spectra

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
