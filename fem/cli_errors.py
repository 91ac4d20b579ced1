"""How the ``fem`` commands report an error: one ``error:`` line and exit status 1, or the
traceback with ``--debug`` (shared by `fem.cli` and `fem.study.cli`)."""

from __future__ import annotations

import functools
import sys

import click

from fem.errors import FEMError


def one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if isinstance(exc, (FEMError, OSError)) else f"{type(exc).__name__}: {text}"


def clean_errors(command):
    """Add ``--debug``; without it an exception becomes one ``error:`` line and exit code 1."""
    @click.option("--debug", is_flag=True, help="Show the full traceback of an error.")
    @functools.wraps(command)
    def wrapper(*args, debug: bool, **kwargs):
        try:
            return command(*args, debug=debug, **kwargs)
        except (click.ClickException, click.exceptions.Exit, click.Abort):
            raise
        except Exception as exc:
            if debug:
                raise
            click.echo(f"error: {one_line(exc)}", err=True)
            sys.exit(1)
    return wrapper
