"""``fpro demo``: the main job on the built-in engine (what ``make demo`` runs)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.cli.route import run_routes


def demo(
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("out/demo"),
) -> None:
    """Route all eight pipes of the built-in aeroengine: the shipped policies' routes and
    the fitted search routes, each closed on its port; the shortest closed pipe wins."""
    run_routes("aeroengine", [], True, None, out, title="fpro demo")
