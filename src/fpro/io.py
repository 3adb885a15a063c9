"""Files in and out: atomic output (a file is either written whole or not at all), JSON
and CSV text, and settings files read into validated configs with one-line errors."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from fpro.errors import FproError, InputError

if TYPE_CHECKING:
    from pydantic import BaseModel, ValidationError

M = TypeVar("M", bound="BaseModel")


def _umask_mode() -> int:
    """0o666 minus the process umask (the mode ``open()`` would give a new file)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_DEFAULT_MODE = _umask_mode()


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` and rename it over ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    if path.is_dir():
        raise FproError(f"{path}: is a folder, not a file: give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FproError(f"{path.parent}: cannot create output folder: {exc.strerror}") from exc
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise FproError(f"{path.parent}: cannot write in this folder: {exc.strerror}") from exc
    try:
        os.chmod(tmp, _DEFAULT_MODE)  # mkstemp makes 0600; outputs get the usual umask mode
        with os.fdopen(fd, mode, **kwargs) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_open(path, "w", encoding="utf-8") as handle:
        handle.write(text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)


def atomic_write_json(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def remove_stale_temps(folder: str | Path, names: tuple[str, ...]) -> list[Path]:
    """Delete the temporary files :func:`atomic_open` leaves when a process is killed while
    writing one of ``names`` in ``folder`` (``.NAME.*.tmp``); returns what was removed."""
    folder = Path(folder)
    removed = []
    if not folder.is_dir():
        return removed
    for name in names:
        for stale in folder.glob(f".{name}.*.tmp"):
            with contextlib.suppress(FileNotFoundError):
                stale.unlink()
                removed.append(stale)
    return removed


def json_safe(value: Any) -> Any:
    """``value`` in plain JSON types: numpy arrays and scalars as Python values, tuples as
    lists, keys as strings, NaN and infinities as None (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def csv_text(rows: Iterable[dict[str, Any]], columns: Sequence[str]) -> str:
    """CSV text with a header of ``columns`` and one line per row (``\n`` line ends)."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


def load_yaml(text: str) -> Any:
    """``yaml.safe_load`` that refuses a key given twice in one mapping (a YAML error
    naming the key and its line), where PyYAML would silently keep the last value."""
    import yaml

    class _Strict(yaml.SafeLoader):
        pass

    def mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return loader.construct_mapping(node)

    _Strict.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return yaml.load(text, Loader=_Strict)


def yaml_problem(exc: Exception) -> str:
    """`` at line L, column C: <problem>`` of a YAML syntax error (the file's own line,
    not the parser's text of the input)."""
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    return f"{where}: {getattr(exc, 'problem', None) or 'syntax error'}"


def read_mapping(path: str | Path) -> dict[str, Any]:
    """A YAML (or JSON) file of settings as a mapping; empty: {}. A missing, unreadable or
    malformed file, or one that is not a mapping, is an InputError naming the file (and,
    for a syntax error, the line and column)."""
    import yaml

    path = Path(path)
    try:
        data = load_yaml(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("file not found", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {getattr(exc, 'strerror', None) or exc}",
                         file=path) from None  # fmt: skip
    except yaml.YAMLError as exc:
        raise InputError(f"not valid YAML{yaml_problem(exc)}", file=path) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise InputError("must be a mapping of settings", file=path, value=type(data).__name__)
    return data


#: Marks a value that the input does not hold.
_ABSENT: Any = object()
#: Shorter words for pydantic's error types in a document the user wrote.
_DOCUMENT_MESSAGES = {
    "extra_forbidden": "unknown key",
    "missing": "required key is missing",
}


def _document_path(loc: tuple[int | str, ...], data: Any) -> tuple[str, Any]:
    """``('obstacles', 3, 'cylinder', 'radius')`` -> ``'obstacles[3].radius'`` and the input
    value found there. Union tags that pydantic inserts (not keys of the input) are dropped."""
    text = ""
    node = data
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
            node = node[part] if isinstance(node, list | tuple) and part < len(node) else _ABSENT
            continue
        if isinstance(node, dict) and part not in node and node.get("type") == part:
            continue  # discriminated-union tag
        if not isinstance(node, dict) and node is not _ABSENT:
            continue  # a union member's name under a value, e.g. 'constrained-float'
        text += f".{part}" if text else part
        node = node.get(part, _ABSENT) if isinstance(node, dict) else _ABSENT
    return text or "(top level)", node


def input_error(exc: ValidationError, *, file: str | Path | None = None,
                prefix: Sequence[str] = (), data: Any = _ABSENT) -> InputError:  # fmt: skip
    """The first error of a pydantic ``exc`` as an InputError naming file, field and value.

    By default: pydantic's message, the field dotted after ``prefix`` and the input value.
    With ``data`` (the document as the user wrote it, e.g. a scene file): the field as a
    path into it (``obstacles[3].radius``, union tags dropped) and the value found there,
    shorter messages for unknown and missing keys, short lists and unknown ``type`` tags,
    and the count of further problems.
    """
    errors = exc.errors(include_url=False)
    err = errors[0]
    if data is _ABSENT:
        field = ".".join([*prefix, *(str(p) for p in err["loc"])]) or None
        return InputError(err["msg"], file=file, field=field, value=err.get("input"))
    # a value a union refuses fails once per member: report the member that got furthest
    # into it (a list's bad element, not 'not a number'), count the rest as one problem
    first = _document_path(tuple(err["loc"]), data)[0]
    alike = [e for e in errors if _document_path(tuple(e["loc"]), data)[0].startswith(first)]
    err = max(alike, key=lambda e: len(e["loc"]))
    others = len(errors) - len(alike)
    loc, kind = tuple(err["loc"]), err["type"]
    message = _DOCUMENT_MESSAGES.get(kind, err["msg"]).removeprefix("Value error, ")
    if kind == "missing" and loc and isinstance(loc[-1], int):
        loc, message = loc[:-1], "too few values"  # a short list for a fixed-size tuple
    elif kind == "union_tag_invalid":
        loc = (*loc, "type")
        message = f"unknown type (expected one of {err['ctx']['expected_tags']})"
    path, value = _document_path(loc, data)
    if value is _ABSENT:
        value = err.get("input", _ABSENT)
    if message == _DOCUMENT_MESSAGES["missing"]:
        return InputError(message, file=file, field=path)
    if others:
        message += f" (and {others} more problem(s))"
    return InputError(message, file=file, field=path, value=value)


def validated(model: type[M], data: Any, *, file: str | Path | None = None,
              prefix: Sequence[str] = ()) -> M:  # fmt: skip
    """``model.model_validate(data)``; a validation error becomes :func:`input_error`'s
    InputError naming the file, the dotted field (after ``prefix``) and the value."""
    from pydantic import ValidationError

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise input_error(exc, file=file, prefix=prefix) from None


def read_points_text(file: Path) -> NDArray[np.float64]:
    """(M, 3) points of a CSV or XYZ text file, mm: one point per line, x y z separated by
    commas, semicolons or blanks, ``#`` comments; a header naming ``x``/``x_mm`` columns
    picks those (fpro's own CSV starts with ``s_mm``), otherwise the first three numbers
    are used. Errors name the file and the line."""
    try:
        lines = file.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {getattr(exc, 'strerror', None) or exc}",
                         file=file) from None  # fmt: skip
    columns = (0, 1, 2)
    rows: list[list[float]] = []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        parts = text.replace(",", " ").replace(";", " ").split()
        try:
            values = [float(v) for v in parts]
        except ValueError:
            if not rows:  # the header
                names = [p.lower().removesuffix("_mm") for p in parts]
                if {"x", "y", "z"} <= set(names):
                    columns = (names.index("x"), names.index("y"), names.index("z"))
                continue
            raise InputError(f"line {number}: not numbers", file=file, value=text) from None
        if len(values) <= max(columns):
            raise InputError(f"line {number}: needs x, y, z", file=file, value=text)
        rows.append([values[c] for c in columns])
    if len(rows) < 2:
        raise InputError("needs at least two points (x, y, z per line)", file=file)
    points = np.array(rows)
    if not np.isfinite(points).all():
        raise InputError("holds a non-finite coordinate", file=file)
    return points
