"""Save and load fpro's torch files: the training checkpoint and the best policy.

Both are plain dicts of tensors and JSON-like values, written atomically and read with
``torch.load(weights_only=True)``; each carries a ``format`` tag and a version so that a
corrupt, truncated or foreign file gets a one-line :class:`~fpro.errors.FproError`.
"""

from __future__ import annotations

import io
import pickle
import re
import warnings
import zipfile
from pathlib import Path
from typing import Any

import torch

from fpro.errors import FproError
from fpro.io import atomic_write_bytes

POLICY_FORMAT = "fpro-policy"
CHECKPOINT_FORMAT = "fpro-train-checkpoint"
VERSION = 1

#: What torch.load raises on a file that is not a (safe) torch file.
_LOAD_ERRORS = (
    pickle.UnpicklingError, RuntimeError, EOFError, zipfile.BadZipFile, ValueError, OSError,
    AttributeError, TypeError,
)  # fmt: skip


def save_torch_file(path: str | Path, fmt: str, payload: dict[str, Any]) -> None:
    """Write ``payload`` tagged with ``fmt`` and the version to ``path`` atomically."""
    buffer = io.BytesIO()
    torch.save({"format": fmt, "version": VERSION, **payload}, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load_torch_file(path: str | Path, fmt: str) -> dict[str, Any]:
    """Read a file written by :func:`save_torch_file` with format ``fmt``.

    Raises :class:`FproError` naming the file when it is missing, unreadable, not a torch
    file, holds objects other than tensors and plain values, or has another format.
    """
    path = Path(path)
    what = "policy" if fmt == POLICY_FORMAT else "training checkpoint"
    if not path.is_file():
        raise FproError(f"{path}: no such {what} file")
    try:
        with warnings.catch_warnings():  # torch warns of foreign pickle protocols
            warnings.simplefilter("ignore", UserWarning)
            data = torch.load(path, map_location="cpu", weights_only=True)
    except _LOAD_ERRORS as exc:
        raise FproError(_load_failure(path, what, exc)) from exc
    if not isinstance(data, dict) or "format" not in data:
        raise FproError(f"{path}: not an fpro {what} file (no 'format' tag)")
    if data["format"] != fmt:
        raise FproError(f"{path}: is a {data['format']!r} file, expected an fpro {what}")
    if data.get("version") != VERSION:
        raise FproError(
            f"{path}: {what} version {data.get('version')!r} is not supported (expected {VERSION})"
        )
    return data


def _load_failure(path: Path, what: str, exc: BaseException) -> str:
    """Our own message for a file torch refused: code it would run, not a torch file at
    all, or else torch's first line (a second line, only when it is something else)."""
    text = str(exc)
    code = re.search(r"GLOBAL ([\w.]+)", text)
    if code:
        return (f"{path}: refused: the file would run code (GLOBAL {code.group(1)}); "
                f"not an fpro {what}")
    if isinstance(exc, zipfile.BadZipFile | EOFError | pickle.UnpicklingError) or any(
        marker in text for marker in _NOT_TORCH
    ):
        return f"{path}: not an fpro {what} (not a torch file)"
    first = text.strip().splitlines()[0] if text.strip() else type(exc).__name__
    return f"{path}: not a readable fpro {what}\n  torch: {first}"


#: What torch says of bytes that are no torch file at all.
_NOT_TORCH = ("invalid load key", "failed finding central directory", "zip archive",
              "could not find MARK", "pickle data was truncated")  # fmt: skip
