"""One run's ``result.json``: a ``MethodResult`` plus the bench identity, written atomically.

The file exists only once the run has finished (it is written last, whole or not at all),
so the bench skips every run folder that has one. It records the scene and the requested
budget; a folder from another scene or budget is an error, not a silent reuse.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from fpro.errors import FproError
from fpro.geometry.path import PipePath
from fpro.io import atomic_write_json, json_safe
from fpro.methods.registry import MethodResult

RESULT_FILE = "result.json"
FORMAT = "fpro-bench-result"
VERSION = 1


def _array(values: Any, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    """A float array from JSON (None cells, the writer's NaN, back to NaN)."""
    arr = np.array([[np.nan if v is None else v for v in row] for row in values] if shape_tail
                   else [np.nan if v is None else v for v in values], dtype=np.float64)
    return arr.reshape(-1, *shape_tail)


def result_to_dict(result: MethodResult, *, scene: str, scene_digest: str, budget: int,
                   run_dir: Path) -> dict:
    """The JSON document of ``result`` (paths relative to ``run_dir``)."""

    progress = None
    if result.progress_csv is not None:
        progress = Path(result.progress_csv)
        progress = str(progress.relative_to(run_dir)) if progress.is_relative_to(run_dir) \
            else str(progress)
    return json_safe({
        "format": FORMAT, "version": VERSION, "scene": scene, "scene_digest": scene_digest,
        "budget": int(budget),
        "method": result.method, "pipe": result.pipe, "seed": int(result.seed),
        "steps": int(result.steps), "wall_s": float(result.wall_s),
        "metrics": dict(result.metrics),
        "refined": None if result.refined is None else dict(result.refined),
        "progress_csv": progress,
        "path": None if result.path is None else result.path.to_dict(spacing=None),
        "samples": {
            "s": np.asarray(result.s, float).tolist(),
            "kappa": np.asarray(result.kappa, float).tolist(),
            "tau": np.asarray(result.tau, float).tolist(),
            "xyz": None if result.xyz is None else np.asarray(result.xyz, float).tolist(),
        },
    })  # fmt: skip


def save_result(run_dir: Path, result: MethodResult, *, scene: str, scene_digest: str,
                budget: int) -> Path:
    """Write ``run_dir/result.json`` atomically; returns its path."""
    file = Path(run_dir) / RESULT_FILE
    atomic_write_json(file, result_to_dict(result, scene=scene, scene_digest=scene_digest,
                                           budget=budget, run_dir=Path(run_dir)))  # fmt: skip
    return file


def read_document(file: Path) -> dict[str, Any]:
    """The checked JSON document of a result file; FproError naming the file otherwise."""
    try:
        doc = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FproError(f"{file}: not a readable bench result ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise FproError(f"{file}: not an fpro bench result (format tag missing)")
    if doc.get("version") != VERSION:
        raise FproError(f"{file}: bench result version {doc.get('version')!r} is not supported")
    return doc


def load_result(file: Path) -> MethodResult:
    """The ``MethodResult`` stored in ``file`` (a result.json)."""
    file = Path(file)
    doc = read_document(file)
    try:
        samples = doc["samples"]
        progress = doc["progress_csv"]
        return MethodResult(
            method=str(doc["method"]), pipe=str(doc["pipe"]), seed=int(doc["seed"]),
            steps=int(doc["steps"]), wall_s=float(doc["wall_s"]),
            path=None if doc["path"] is None else PipePath.from_dict(doc["path"], file=file),
            xyz=None if samples["xyz"] is None else _array(samples["xyz"], (3,)),
            s=_array(samples["s"]), kappa=_array(samples["kappa"]), tau=_array(samples["tau"]),
            metrics=dict(doc["metrics"]),
            refined=None if doc["refined"] is None else dict(doc["refined"]),
            progress_csv=None if progress is None else file.parent / progress,
        )  # fmt: skip
    except (KeyError, TypeError, ValueError) as exc:
        raise FproError(f"{file}: damaged bench result ({type(exc).__name__}: {exc})") from None
