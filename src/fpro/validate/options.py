"""Build a typed config from command-line values; a bad value is a one-line InputError."""

from __future__ import annotations

from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from fpro.errors import InputError

M = TypeVar("M", bound=BaseModel)


def build(model: type[M], options: dict[str, str], **values: Any) -> M:
    """``model(**values)``; a validation error names the CLI option (``options[field]``)."""
    try:
        return model(**values)
    except ValidationError as exc:
        err = exc.errors()[0]
        name = str(err["loc"][0]) if err["loc"] else "?"
        option = options.get(name, name)
        raise InputError(err["msg"], field=option, value=values.get(name)) from None
