"""Guide routes kept on disk, so that a task's seeds and ablations search for it once.

The guide route (:func:`fpro.agents.envs.guide_route`, the shortest closed search pipe)
takes minutes on a large scene (docs/training.md, "The guide route is searched once per
task"). It depends on the scene's content (the collision field's key: obstacles, grid and
settings), the task's ports, the numba thread count (the search's result does,
docs/benchmarks.md) and the guide's own settings; the cache key holds them all with
``GUIDE_VERSION``. A task whose search closes no pipe is kept too, as its message, so
that the next run falls back without searching again.
A missing, stale or corrupt entry is searched again, never trusted.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fpro.errors import FproError
from fpro.io import atomic_open

#: Bump when the guide of the same scene and task would change (invalidates the cache).
GUIDE_VERSION = 3  # 3: every free-space start tried, corridors from 15 mm


def guide_key(scene: Any, task_name: str) -> str:
    """The cache key of ``task_name``'s guide route in ``scene``."""
    import numba

    from fpro.agents.envs import GUIDE_LEAD_OUT_MM, GUIDE_SPACING_MM
    from fpro.scene.field import field_key, grid_layout

    content = {
        "field": field_key(scene, grid_layout(scene)[0]),
        "task": scene.task_fingerprint(task_name),
        "numba_threads": numba.get_num_threads(),
        "spacing_mm": GUIDE_SPACING_MM,
        "lead_out_mm": GUIDE_LEAD_OUT_MM,
        "version": GUIDE_VERSION,
    }
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def _path(cache_dir: Path, scene: Any, task_name: str, key: str) -> Path:
    from fpro.scene.field import cache_stem

    return cache_dir / f"guide-{cache_stem(f'{scene.name}-{task_name}', 60)}-{key[:24]}.npz"


def _read(path: Path, key: str) -> tuple[np.ndarray | None, str] | None:
    """(guide or None, failure message) of a valid entry; None when there is none."""
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            guide = data["guide"]
        valid = meta.get("key") == key and guide.ndim == 2 and guide.shape[1] == 3
        if valid and not meta.get("error"):
            valid = len(guide) >= 2 and bool(np.isfinite(guide).all())
    except Exception:  # truncated zip, bad header, bad JSON...: search again
        valid = False
    if not valid:
        warnings.warn(f"{path}: guide route cache is corrupt or stale; searching again",
                      stacklevel=3)  # fmt: skip
        return None
    error = str(meta.get("error") or "")
    return (None if error else guide), error


def _write(path: Path, key: str, guide: np.ndarray, error: str = "") -> None:
    try:
        with atomic_open(path, "wb") as handle:
            np.savez(handle, guide=guide, meta=np.array(json.dumps({"key": key, "error": error})))
    except (OSError, FproError) as exc:
        warnings.warn(f"{path}: cannot write the guide route cache ({exc})", stacklevel=3)


def cached_guide_route(
    scene: Any,
    task_name: str,
    cache_dir: str | Path | None = None,
    before_search: Callable[[], object] | None = None,
) -> tuple[np.ndarray, bool]:
    """(guide route (M, 3), whether it came from the cache) of ``task_name``; FproError,
    from the cache too, when no search pipe closes. ``before_search`` is called when the
    cache has no entry and the search begins. ``cache_dir`` defaults to the field cache's
    (``$FPRO_CACHE_DIR`` or ``~/.cache/fpro``)."""
    from fpro.agents.envs import guide_route
    from fpro.scene.field import default_cache_dir

    key = guide_key(scene, task_name)
    path = _path(Path(cache_dir) if cache_dir else default_cache_dir(), scene, task_name, key)
    cached = _read(path, key)
    if cached is not None:
        guide, error = cached
        if guide is None:
            raise FproError(error)
        return guide, True
    if before_search is not None:
        before_search()
    try:
        guide = guide_route(scene, task_name)
    except FproError as exc:
        _write(path, key, np.zeros((0, 3)), str(exc) or type(exc).__name__)
        raise
    _write(path, key, guide)
    return guide, False
