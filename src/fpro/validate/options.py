"""Typed configs from the command line and an optional YAML file; bad values are one-line
InputErrors naming the option (or the field of the YAML file)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import typer
import yaml
from pydantic import BaseModel, ValidationError

from fpro.errors import InputError

M = TypeVar("M", bound=BaseModel)


def load_yaml(path: Path) -> dict[str, Any]:
    """A YAML mapping of config fields; a missing or malformed file is an InputError."""
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("file not found", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", file=path) from None
    except yaml.YAMLError as exc:
        raise InputError(f"malformed YAML: {exc}".replace("\n", " "), file=path) from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise InputError("must be a mapping of settings", file=path, value=type(doc).__name__)
    return doc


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
