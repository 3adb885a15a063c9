"""Typed configs from the command line and an optional YAML file; bad values are one-line
InputErrors naming the option (or the field of the YAML file)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import typer
from pydantic import BaseModel, ValidationError

from fpro.errors import InputError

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
    """``model(**values)``. A validation error names the CLI option ``options[field]`` when
    that field came from the command line (``from_cli``; all of them by default), else the
    dotted field of the YAML ``file``."""
    try:
        return model(**values)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = [str(p) for p in err["loc"]] or ["?"]
        value: Any = values
        for key in loc:
            value = value.get(key) if isinstance(value, dict) else None
        if from_cli is None or loc[-1] in from_cli:
            raise InputError(err["msg"], field=options.get(loc[-1], loc[-1]), value=value) from None
        raise InputError(err["msg"], file=file, field=".".join(loc), value=value) from None
