"""Typed configs from the command line and an optional YAML file; bad values are one-line
InputErrors naming the option (or the field of the YAML file)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import typer
from pydantic import BaseModel

from fpro.errors import InputError
from fpro.io import validated

M = TypeVar("M", bound=BaseModel)


def explicit(ctx: typer.Context) -> set[str]:
    """Names of the parameters given on the command line (not left at their default)."""
    return {
        name
        for name in ctx.params
        if (src := ctx.get_parameter_source(name)) is not None and src.name != "DEFAULT"
    }


def build(
    model: type[M],
    options: dict[str, str],
    values: dict[str, Any],
    from_cli: set[str] | None = None,
    file: Path | None = None,
) -> M:
    """``model`` validated from ``values`` (:func:`fpro.io.validated`). An error names the CLI
    option ``options[field]`` when that field came from the command line (``from_cli``;
    all of them by default), else the dotted field of the YAML ``file``."""
    try:
        return validated(model, values, file=file)
    except InputError as exc:
        name = (exc.field or "?").rsplit(".", 1)[-1]
        if from_cli is None or name in from_cli:
            raise InputError(exc.reason, field=options.get(name, name), value=exc.value) from None
        raise
