"""Save and load fpro's torch files: the training checkpoint and the best policy.

Both are plain dicts of tensors and JSON-like values, written atomically and read with
``torch.load(weights_only=True)``; each carries a ``format`` tag and a version so that a
corrupt, truncated or foreign file gets a one-line :class:`~fpro.errors.FproError`.
"""

from __future__ import annotations

import io
import pickle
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
        data = torch.load(path, map_location="cpu", weights_only=True)
    except _LOAD_ERRORS as exc:
        first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FproError(f"{path}: not a readable fpro {what} ({first_line[:160]})") from exc
    if not isinstance(data, dict) or "format" not in data:
        raise FproError(f"{path}: not an fpro {what} file (no 'format' tag)")
    if data["format"] != fmt:
        raise FproError(f"{path}: is a {data['format']!r} file, expected an fpro {what}")
    if data.get("version") != VERSION:
        raise FproError(
            f"{path}: {what} version {data.get('version')!r} is not supported (expected {VERSION})"
        )
    return data
