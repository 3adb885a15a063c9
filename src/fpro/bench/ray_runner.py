"""Bench jobs as Ray tasks: each run on a worker, shipped back whole into the store.

A task (``run_packed``) runs one method x pipe x seed in a temporary folder on its worker,
with its stated CPUs and thread pools to match, writes ``result.json`` there and returns
the folder as a tar; the driver unpacks it beside its place in the store and renames it in
(``fpro.bench.store.install_run``), so workers need no shared file system and a store
never holds half a run. The same seeds give the same numbers as the sequential path.
docs/scale-out.md has the command lines.
"""

from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path
from typing import Any

from fpro.bench.store import (
    RESULT_FILE,
    Key,
    install_run,
    load_result,
    pack_folder,
    run_dir,
    save_result,
)
from fpro.distributed import limit_threads, one_line, ray_session
from fpro.methods.registry import METHODS
from fpro.methods.result import MethodResult
from fpro.scene import Scene


def run_packed(scene: Scene, method: str, pipe: str, seed: int, steps: int,
               cpus: int = 1) -> bytes:
    """One run in a fresh folder with ``cpus`` threads; the folder packed (tar bytes)."""
    limit_threads(cpus)
    with tempfile.TemporaryDirectory(prefix="fpro-run-") as tmp:
        folder = Path(tmp) / "run"
        folder.mkdir()
        result = METHODS[method](scene, pipe, seed, steps, folder)
        save_result(folder, result, scene=scene.name, scene_digest=scene.digest, budget=steps)
        return pack_folder(folder)


class RayExecutor:
    """Up to ``workers`` jobs at once as Ray tasks of ``cpus_per_job`` CPUs each, on a
    local Ray (started here) or the cluster at ``address``."""

    def __init__(self, scene: Scene, out: Path, steps: int, *, workers: int,
                 cpus_per_job: int = 1, address: str | None = None) -> None:
        self.out, self.steps, self.capacity = Path(out), steps, int(workers)
        self._stack = contextlib.ExitStack()
        self.ray = self._stack.enter_context(
            ray_session(address, workers * cpus_per_job, cpus_per_job, "--workers", workers))
        self._task = self.ray.remote(run_packed).options(num_cpus=cpus_per_job, max_retries=0)
        self._scene = self.ray.put(scene)
        self._cpus = cpus_per_job
        self._refs: dict[Any, Key] = {}

    def submit(self, key: Key) -> None:
        method, pipe, seed = key
        ref = self._task.remote(self._scene, method, pipe, seed, self.steps, self._cpus)
        self._refs[ref] = key

    def next_done(self) -> tuple[Key, MethodResult | str]:
        (ref,), _ = self.ray.wait(list(self._refs), num_returns=1)
        key = self._refs.pop(ref)
        try:
            data = self.ray.get(ref)
        except self.ray.exceptions.RayError as exc:
            return key, one_line(exc)
        final = run_dir(self.out, *key)
        install_run(final, data=data)
        return key, load_result(final / RESULT_FILE)

    def close(self) -> None:
        for ref in self._refs:
            with contextlib.suppress(Exception):
                self.ray.cancel(ref, force=True)
        self._refs.clear()
        self._stack.close()
