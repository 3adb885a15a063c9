"""The ``fpro`` command line: a thin layer over the Python API.

Each command group lives in its own module and is registered here. User mistakes
(:class:`fpro.errors.FproError`) are printed on one line with exit code 2.
"""

from __future__ import annotations

import sys

import typer

from fpro import __version__
from fpro.errors import FproError

app = typer.Typer(
    name="fpro",
    help="Design free-form aeroengine pipes that a six-axis free-bending machine can make.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"fpro {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """fpro: Frenet-based pipe routing optimisation (FPRO)."""


def _register() -> None:
    """Attach the command groups (imported here so ``fpro --help`` stays fast to read)."""
    from fpro.cli import commands

    commands.register(app)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    _register()
    try:
        app(args=argv, standalone_mode=True)
    except FproError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
