"""The ``fem`` command line (click): a thin layer over the scripting API."""

from __future__ import annotations

import click

import fem


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(fem.__version__, "--version", prog_name="fem")
def main():
    """fem: response-history analysis of structures on triple friction pendulum bearings."""


@main.command()
def demo():
    """The shear building of Fenz & Constantinou (2008): for now its fixed-base modal check."""
    from models.buildings import add_superstructure

    model = fem.Model(ndm=3)
    add_superstructure(model, fixed_base=True)
    result = fem.modal_analysis(model, n_modes=3)
    click.echo("Fixed-base superstructure (spec section 7), first three modes:")
    for i, (t, f) in enumerate(zip(result.periods, result.frequencies, strict=True), 1):
        click.echo(f"  mode {i}: T = {t:.4f} s  f = {f:.3f} Hz")
    click.echo("  paper: T = 0.200 s in both principal directions")
