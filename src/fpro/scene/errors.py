"""Pydantic validation errors as one-line :class:`fpro.errors.InputError` messages."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import ValidationError

from fpro.errors import InputError

_UNSET: Any = object()

_MESSAGES = {
    "extra_forbidden": "unknown key",
    "missing": "required key is missing",
}


def field_path(loc: tuple[int | str, ...], data: Any) -> tuple[str, Any]:
    """``('obstacles', 3, 'cylinder', 'radius')`` -> ``'obstacles[3].radius'`` and the input
    value found there. Union tags that pydantic inserts (not keys of the input) are dropped."""
    text = ""
    node = data
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
            node = node[part] if isinstance(node, list | tuple) and part < len(node) else _UNSET
            continue
        if isinstance(node, dict) and part not in node and node.get("type") == part:
            continue  # discriminated-union tag
        text += f".{part}" if text else part
        node = node.get(part, _UNSET) if isinstance(node, dict) else _UNSET
    return text or "(top level)", node


def to_input_error(exc: ValidationError, file: str | Path, data: Any) -> InputError:
    """The first error of ``exc`` as an InputError naming file, field path and value."""
    err = exc.errors(include_url=False)[0]
    loc, kind = tuple(err["loc"]), err["type"]
    message = _MESSAGES.get(kind, err["msg"]).removeprefix("Value error, ")
    if kind == "missing" and loc and isinstance(loc[-1], int):
        loc, message = loc[:-1], "too few values"  # a short list for a fixed-size tuple
    elif kind == "union_tag_invalid":
        loc = (*loc, "type")
        message = f"unknown type (expected one of {err['ctx']['expected_tags']})"
    path, value = field_path(loc, data)
    if value is _UNSET:
        value = err.get("input", _UNSET)
    if message == _MESSAGES["missing"]:
        return InputError(message, file=file, field=path)
    if len(exc.errors()) > 1:
        message += f" (and {len(exc.errors()) - 1} more problem(s))"
    return InputError(message, file=file, field=path, value=value)
