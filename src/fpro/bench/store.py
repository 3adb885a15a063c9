"""The bench store: ``OUT/runs/<method>/<pipe>/seed<k>/`` folders, each with a ``result.json``.

``result.json`` is a ``MethodResult`` plus the bench identity, written atomically and last:
it exists only once the run has finished, so the bench skips every run folder that has one.
It records the scene and the requested budget; a folder from another scene or budget is an
error, not a silent reuse. A run done elsewhere (a Ray worker, another store) arrives as a
whole folder: unpacked or copied beside its place, then renamed into it (``install_run``).
Tables and figures are always rebuilt from every result in the store (``load_store``).
"""

from __future__ import annotations

import io
import json
import re
import shutil
import tarfile
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from fpro.errors import FproError
from fpro.geometry.path import PipePath
from fpro.io import atomic_write_json, json_safe
from fpro.methods.result import MethodResult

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
    return result_from_document(read_document(file), file)


def result_from_document(doc: dict[str, Any], file: Path) -> MethodResult:
    """The ``MethodResult`` of a checked document read from ``file``."""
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


Key = tuple[str, str, int]
_SEED = re.compile(r"seed(\d+)")


def run_dir(out: Path, method: str, pipe: str, seed: int) -> Path:
    """The folder of one run in the store ``out``."""
    return Path(out) / "runs" / method / pipe / f"seed{seed}"


def stored_runs(out: Path) -> Iterator[tuple[Key, Path]]:
    """((method, pipe, seed), result file) of every finished run in the store, sorted."""
    for file in sorted(Path(out).glob("runs/*/*/seed*/" + RESULT_FILE)):
        folder = file.parent
        match = _SEED.fullmatch(folder.name)
        if match and folder.is_dir():
            yield (folder.parent.parent.name, folder.parent.name, int(match.group(1))), file


def check_identity(doc: dict[str, Any], file: Path, scene_digest: str, budget: int,
                   scene_name: str) -> None:
    """FproError unless ``doc`` was run on this scene with this budget."""
    if doc.get("scene_digest") != scene_digest or doc.get("budget") != budget:
        same = "the same" if doc.get("scene_digest") == scene_digest else "another"
        raise FproError(
            f"{file}: was run on {same} scene ({doc.get('scene')!r}) with --steps "
            f"{doc.get('budget')}, not {scene_name!r} with --steps {budget}; use another --out "
            "or those settings"
        )


def load_store(out: Path, scene_digest: str, budget: int, scene_name: str
               ) -> dict[Key, MethodResult]:
    """Every finished run of the store, checked to share the scene and the budget."""
    found: dict[Key, MethodResult] = {}
    for key, file in stored_runs(out):
        doc = read_document(file)
        check_identity(doc, file, scene_digest, budget, scene_name)
        found[key] = result_from_document(doc, file)
    return found


def store_identity(out: Path) -> tuple[str, str, int] | None:
    """(scene name, scene digest, budget) of the store's first result; None if empty."""
    for _, file in stored_runs(out):
        doc = read_document(file)
        return str(doc.get("scene")), str(doc.get("scene_digest")), int(doc.get("budget", -1))
    return None


def pack_folder(folder: Path) -> bytes:
    """The folder's files as an uncompressed tar (a run shipped back from a worker)."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as tar:
        for path in sorted(Path(folder).rglob("*")):
            tar.add(path, arcname=str(path.relative_to(folder)), recursive=False)
    return buffer.getvalue()


def _part(final: Path, tag: str) -> Path:
    return final.with_name(f".{final.name}.{tag}-{uuid.uuid4().hex[:12]}")


def install_run(final: Path, *, data: bytes | None = None, source: Path | None = None) -> bool:
    """Put a finished run folder at ``final`` whole: unpack ``data`` (``pack_folder``) or
    copy ``source`` beside it, then rename it in. A leftover unfinished folder at ``final``
    (a killed run) is replaced; a finished one is kept and False returned. The caller holds
    the run's claim."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    part = _part(final, "part")
    try:
        if data is not None:
            with tarfile.open(fileobj=io.BytesIO(data), mode="r") as tar:
                tar.extractall(part, filter="data")
        elif source is not None:
            shutil.copytree(source, part)
        else:
            raise ValueError("give data or source")
        if not (part / RESULT_FILE).is_file():
            raise FproError(f"{final}: the run arrived without its {RESULT_FILE}")
        if (final / RESULT_FILE).is_file():
            return False
        old = None
        if final.exists():
            old = _part(final, "old")
            final.rename(old)
        part.rename(final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return True
    finally:
        if part.exists():
            shutil.rmtree(part, ignore_errors=True)
