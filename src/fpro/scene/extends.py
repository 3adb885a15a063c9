"""Scene inheritance: ``extends: BASE`` builds a scene on top of another one.

A variant of an engine (more tasks, another port, a changed bending radius) names its
base, a built-in scene or a file relative to its own, and states only what differs
(docs/scene-format.md):

* ``obstacles``, ``ports`` and ``pipes``: the base's entries first, then the file's own;
  names must stay unique across both.
* any other mapping (``manufacturing``, ``bounds``) is merged key by key, the file's own
  values winning; any other value replaces the base's.
* ``name`` and ``description`` are never inherited: a variant is a scene of its own
  (policies and run files are looked up by scene name).

Mesh and CAD ``file`` paths of the base stay relative to the base's folder.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from fpro.errors import InputError

#: Keys whose lists are concatenated, base first.
APPENDED_KEYS = ("obstacles", "ports", "pipes")
#: Keys a variant never takes from its base.
OWN_KEYS = ("name", "description")


def resolve_extends(
    data: dict[str, Any],
    *,
    file: str,
    base_dir: Path,
    read: Callable[[str | Path], tuple[Any, str, Path]],
    chain: tuple[str, ...] = (),
) -> dict[str, Any]:
    """``data`` with its ``extends`` chain merged in (a copy; ``data`` without the key is
    returned as it is). ``read(source)`` returns ``(data, label, folder)`` of a built-in
    name or a file path, as the scene loader reads them; ``chain`` holds the scenes that
    led here, for the loop check."""
    if "extends" not in data:
        return data
    source = data["extends"]
    if not isinstance(source, str) or not source.strip():
        raise InputError("must name a built-in scene or a scene file", file=file,
                         field="extends", value=source)  # fmt: skip
    if "/" in source or source.endswith((".yaml", ".yml", ".json")):
        target: str | Path = base_dir / source
    else:
        target = source
    base, label, folder = read(target)
    if _key(label) in {_key(f) for f in (*chain, file)}:
        raise InputError("scenes extend each other in a loop: "
                         + " -> ".join((*chain, file, label)), file=file, field="extends",
                         value=source)  # fmt: skip
    if not isinstance(base, dict):
        raise InputError("the base scene must be a mapping of keys", file=label)
    base = resolve_extends(base, file=label, base_dir=folder, read=read, chain=(*chain, file))
    return merge_scene(_absolute_files(base, folder), data)


def merge_scene(base: dict[str, Any], own: dict[str, Any]) -> dict[str, Any]:
    """The merged document of ``own`` on top of ``base`` (rules in the module docstring)."""
    merged = {k: v for k, v in base.items() if k not in OWN_KEYS}
    for key, value in own.items():
        if key == "extends":
            continue
        if key in APPENDED_KEYS and isinstance(value, list):
            merged[key] = [*merged.get(key, []), *value]
        else:
            merged[key] = _merge_value(merged.get(key), value)
    return merged


def _merge_value(base: Any, own: Any) -> Any:
    """Mappings merged key by key (``own`` wins), anything else replaced by ``own``."""
    if isinstance(base, dict) and isinstance(own, dict):
        return {**base, **{k: _merge_value(base.get(k), v) for k, v in own.items()}}
    return own


def _absolute_files(base: dict[str, Any], folder: Path) -> dict[str, Any]:
    """``base`` with each mesh or CAD obstacle's relative ``file`` made absolute."""
    obstacles = base.get("obstacles")
    if not isinstance(obstacles, list):
        return base
    fixed = []
    for ob in obstacles:
        name = ob.get("file") if isinstance(ob, dict) else None
        if isinstance(name, str) and not Path(name).is_absolute():
            ob = {**ob, "file": str((folder / name).resolve())}
        fixed.append(ob)
    return {**base, "obstacles": fixed}


def _key(label: str) -> str:
    """A scene's identity for the loop check: ``builtin:NAME`` or the resolved path."""
    return label if label.startswith("builtin:") else str(Path(label).resolve())
