"""The bench loop: every method x pipe x seed, resumable, safe to share, one progress display.

Each run lives in ``OUT/runs/<method>/<pipe>/seed<k>/`` and is done once it holds
``result.json`` (``fpro.bench.store``); a later invocation skips those runs. Before running,
a run is claimed (``fpro.bench.claims``), so several ``fpro bench`` processes, on one
machine or many sharing the folder, never run one job twice. Runs go one after another in
this process, or as Ray tasks with ``workers > 1`` or a ``ray_address``
(``fpro.bench.ray_runner``, docs/scale-out.md). After the runs: ``results.csv``,
``tables.md``, the figures and ``report.html`` in ``OUT`` (``fpro.bench.tables``,
``fpro.bench.figures``), rebuilt from every result in the store, never from this
process's share alone.

Budget: the paper trains 4 M steps per run; at that budget one seed of the full comparison
is about 10 CPU-hours (the 500 k-step run times of docs/benchmarks.md scaled by 8), so the
default bench runs every method at ``DEFAULT_STEPS`` (``--paper-budget`` for 4 M). Every
method gets the same budget and seeds.
"""

from __future__ import annotations

import contextlib
import os
import platform
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from fpro.bench import paper
from fpro.bench.claims import Claim, claim_file, describe, held, release, try_claim
from fpro.bench.store import (
    RESULT_FILE,
    Key,
    check_identity,
    load_result,
    load_store,
    read_document,
    run_dir,
    save_result,
)
from fpro.errors import InputError
from fpro.io import atomic_write_bytes
from fpro.methods.registry import METHODS
from fpro.methods.result import MethodResult
from fpro.scene import Scene, load_scene

#: The paper's methods (Tables 2-3) plus the search reference, in the default order.
ALL_METHODS = ("fpro", "fpro-n", "fpro-r", "sac", "td3", "ppg", "slpr", "m-slpr", "search")
#: The default bench's stated budget per run (environment steps), the same for every method.
DEFAULT_STEPS = 500_000
#: The paper's budget (Table 1).
PAPER_STEPS = 4_000_000
#: The claim that makes one process at a time the writer of a store's tables.
OUTPUTS_LOCK = "outputs"

Notify = Callable[[str], None]

def settings_text() -> str:
    """The methods' stated settings, read from the defaults of ``PPOConfig``, ``SB3Config``
    and ``PPGConfig`` (a method whose extra is not installed is left out)."""
    from fpro.agents.config import PPOConfig

    c = PPOConfig()
    parts = [
        f"Settings: FPRO rows: PPOConfig (Table 1; {c.num_envs} rows x the task's horizon "
        f"per update, minibatches of {c.minibatch_size:,}, {c.update_epochs} epochs, lr "
        f"{c.learning_rate:g}, gamma {c.gamma:g}, clip {c.clip_coef:g}, alpha {c.noise_alpha:g})."
    ]
    with contextlib.suppress(ImportError):
        from fpro.methods.sb3 import SB3Config

        b = SB3Config()
        parts.append(
            f"SAC, TD3: Stable-Baselines3 with {' x '.join(map(str, b.net_arch))} networks, lr "
            f"{b.learning_rate:g}, gamma {b.gamma:g}, {b.n_envs} rows, {b.gradient_steps} "
            f"gradient step(s) of {b.batch_size} per vector step (one per "
            f"{b.n_envs / b.gradient_steps:g} environment steps), updates after "
            f"{b.learning_starts:,} steps, SAC entropy {b.ent_coef}, TD3 action noise "
            f"{b.action_noise_std:g}."
        )
    with contextlib.suppress(ImportError):
        from fpro.methods.ppg import PPGConfig

        g = PPGConfig()
        parts.append(
            f"PPG: FPRO-PPO's policy phase without noise injection, an auxiliary phase every "
            f"{g.n_iteration} iterations ({g.e_auxiliary} epochs, beta_clone {g.beta_clone:g})."
        )
    parts.append("Best deterministic policy kept (success, l_align, PL).")
    return " ".join(parts)


@dataclass(frozen=True)
class BenchSpec:
    """What to run: ``scene`` (built-in name or file), methods, pipes (None: every task of
    the scene), seeds 0..seeds-1 (or exactly ``seed_list``), the step budget per run, the
    output folder; and how: ``workers`` jobs at once (> 1: Ray tasks of ``cpus_per_job``
    CPUs each), on the Ray cluster at ``ray_address`` when given."""

    scene: str
    out: Path
    methods: tuple[str, ...] = ALL_METHODS
    pipes: tuple[str, ...] | None = None
    seeds: int = 3
    steps: int = DEFAULT_STEPS
    seed_list: tuple[int, ...] | None = None
    workers: int = 1
    cpus_per_job: int = 1
    ray_address: str | None = None

    @property
    def chosen_seeds(self) -> list[int]:
        """The seeds to run: ``seed_list`` if given, else 0..seeds-1."""
        if self.seed_list is not None:
            return list(dict.fromkeys(self.seed_list))
        return list(range(self.seeds))

    @property
    def uses_ray(self) -> bool:
        return self.workers > 1 or self.ray_address is not None


@dataclass
class BenchOutcome:
    """What a bench invocation did and wrote."""

    results: list[MethodResult]
    ran: list[Key] = field(default_factory=list)
    skipped: list[Key] = field(default_factory=list)
    unavailable: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    #: runs another live process holds (claimed): not run here, not in the tables yet
    claimed: list[Key] = field(default_factory=list)
    #: runs that raised on a Ray worker: (key, one-line reason); their claims are released
    failed: list[tuple[Key, str]] = field(default_factory=list)


class Executor(Protocol):
    """Runs claimed jobs: ``capacity`` at once; ``submit`` one, ``next_done`` waits for one
    and returns its key with the result (stored in the run folder) or a failure line."""

    capacity: int

    def submit(self, key: Key) -> None: ...

    def next_done(self) -> tuple[Key, MethodResult | str]: ...

    def close(self) -> None: ...


class LocalExecutor:
    """One job at a time in this process, in the run folder itself (a killed FPRO run
    resumes from its checkpoint); a method's exception propagates."""

    capacity = 1

    def __init__(self, scene: Scene, out: Path, steps: int) -> None:
        self.scene, self.out, self.steps = scene, out, steps
        self.queue: deque[Key] = deque()

    def submit(self, key: Key) -> None:
        self.queue.append(key)

    def next_done(self) -> tuple[Key, MethodResult | str]:
        key = self.queue.popleft()
        folder = run_dir(self.out, *key)
        folder.mkdir(parents=True, exist_ok=True)
        result = METHODS[key[0]](self.scene, key[1], key[2], self.steps, folder)
        save_result(folder, result, scene=self.scene.name, scene_digest=self.scene.digest,
                    budget=self.steps)  # fmt: skip
        return key, result

    def close(self) -> None:
        self.queue.clear()


def check_spec(spec: BenchSpec, scene: Scene) -> tuple[list[str], list[str], list[str]]:
    """(methods, pipes, unavailable methods), or one-line InputErrors naming the option."""
    if not spec.methods:
        raise InputError("name at least one method", field="--methods", value="")
    for m in spec.methods:
        if m not in METHODS and m not in ALL_METHODS:
            known = ", ".join(dict.fromkeys([*ALL_METHODS, *METHODS]))
            raise InputError(f"unknown method (known: {known})", field="--methods", value=m)
    pipes = list(spec.pipes) if spec.pipes else list(scene.tasks)
    if not pipes:
        raise InputError("the scene has no pipe tasks", field="--scene", value=spec.scene)
    for p in pipes:
        if p not in scene.tasks:
            known = ", ".join(scene.tasks) or "none"
            raise InputError(f"no such pipe in {scene.name} (known: {known})", field="--pipes",
                             value=p)
    if spec.seeds < 1:
        raise InputError("must be at least 1", field="--seeds", value=spec.seeds)
    if spec.seed_list is not None and (not spec.seed_list or min(spec.seed_list) < 0):
        raise InputError("give seeds >= 0", field="--seed", value=list(spec.seed_list))
    if spec.workers < 1:
        raise InputError("must be at least 1", field="--workers", value=spec.workers)
    if spec.cpus_per_job < 1:
        raise InputError("must be at least 1", field="--cpus-per-job", value=spec.cpus_per_job)
    if spec.steps < 1:
        raise InputError("must be at least 1", field="--steps", value=spec.steps)
    methods = list(dict.fromkeys(spec.methods))
    unavailable = [m for m in methods if m not in METHODS]
    return methods, list(dict.fromkeys(pipes)), unavailable


def _stored(file: Path, scene: Scene, budget: int) -> MethodResult:
    check_identity(read_document(file), file, scene.digest, budget, scene.name)
    return load_result(file)


def _executor(spec: BenchSpec, scene: Scene, out: Path) -> Executor:
    if not spec.uses_ray:
        return LocalExecutor(scene, out, spec.steps)
    from fpro.bench.ray_runner import RayExecutor

    return RayExecutor(scene, out, spec.steps, workers=spec.workers,
                       cpus_per_job=spec.cpus_per_job, address=spec.ray_address)  # fmt: skip


def run_bench(spec: BenchSpec, *, progress: bool = True, notify: Notify | None = None
              ) -> BenchOutcome:
    """Run what is missing and unclaimed, then write results.csv, tables.md, the figures
    and report.html from every result in the store."""
    import rich.progress as rp

    scene = load_scene(spec.scene)
    methods, pipes, unavailable = check_spec(spec, scene)
    out = Path(spec.out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", field="--out", value=str(out))
    plan = [(m, p, k) for m in methods if m not in unavailable for p in pipes
            for k in spec.chosen_seeds]  # fmt: skip
    outcome = BenchOutcome(results=[], unavailable=unavailable)
    # Check every stored result before running anything (a foreign folder fails at once).
    existing = load_store(out, scene.digest, spec.steps, scene.name)
    stored = {key: existing[key] for key in plan if key in existing}
    columns = (rp.TextColumn("[bold]bench"), rp.BarColumn(), rp.MofNCompleteColumn(),
               rp.TextColumn("{task.description}"), rp.TimeElapsedColumn())
    with rp.Progress(*columns, disable=not progress) as bar:
        say = notify or (lambda line: bar.console.print(line, markup=False, highlight=False))
        for m in unavailable:
            say(f"{m}: not available (not registered in fpro.methods.registry); "
                "reported as n/a")
        if stored:
            say(f"{len(stored)} of {len(plan)} runs finished already in {out}: skipped")
        task = bar.add_task("", total=len(plan))
        for key in plan:
            if key in stored:
                outcome.results.append(stored[key])
                outcome.skipped.append(key)
                bar.advance(task)
        pending = deque(key for key in plan if key not in stored)
        if pending:
            _run_pending(pending, _executor(spec, scene, out), out, scene, spec.steps,
                         outcome, say, lambda text: bar.update(task, description=text),
                         lambda: bar.advance(task))  # fmt: skip
    outcome.files = write_store_outputs(out, scene, spec.steps, methods, unavailable)
    return outcome


def _run_pending(pending: deque[Key], executor: Executor, out: Path, scene: Scene,
                 steps: int, outcome: BenchOutcome, say: Notify,
                 describe_bar: Callable[[str], None], advance: Callable[[], None]) -> None:
    """Claim, run and release every pending job, ``executor.capacity`` at a time."""
    held: dict[Key, tuple[Claim, float]] = {}
    try:
        while pending or held:
            while pending and len(held) < executor.capacity:
                key = pending.popleft()
                folder = run_dir(out, *key)
                claim = try_claim(folder)
                if claim is None:
                    outcome.claimed.append(key)
                    say(f"{' '.join(map(str, key))}: claimed by "
                        f"{describe(claim_file(folder))}: left to it")
                    advance()
                    continue
                if (folder / RESULT_FILE).is_file():  # finished while we looked
                    release(claim)
                    outcome.results.append(_stored(folder / RESULT_FILE, scene, steps))
                    outcome.skipped.append(key)
                    advance()
                    continue
                held[key] = (claim, time.perf_counter())
                executor.submit(key)
                describe_bar(" ".join(f"{m} {p} seed {k}" for m, p, k in held))
            if not held:
                break
            key, done = executor.next_done()
            claim, tick = held.pop(key)
            release(claim)
            method, pipe, seed = key
            if isinstance(done, str):
                outcome.failed.append((key, done))
                say(f"{method} {pipe} seed {seed}: failed: {done}")
            else:
                outcome.results.append(done)
                outcome.ran.append(key)
                say(f"{method} {pipe} seed {seed}: {_summary(done)} "
                    f"({time.perf_counter() - tick:.0f} s)")
            advance()
    finally:
        executor.close()
        for claim, _ in held.values():
            release(claim)


def _summary(r: MethodResult) -> str:
    m = r.metrics
    text = (f"PL {m.get('pl_mm', float('nan')):.1f} mm, "
            f"{'collision-free' if m.get('cfi') else 'collides'}, "
            f"MVR {m.get('mvr_percent', float('nan')):.1f} %")
    if r.refined is not None:
        text += f"; refined {'closed' if r.refined.get('closed') else 'not closed'}"
    return text


def _seed_text(seeds: Sequence[int]) -> str:
    seeds = sorted(set(seeds))
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 1:
        return f"seeds {seeds[0]}-{seeds[-1]}"
    return ("seed " if len(seeds) == 1 else "seeds ") + ", ".join(map(str, seeds))


def preamble(scene: Scene, steps: int, methods: Sequence[str], pipes: Sequence[str],
             seeds: Sequence[int], unavailable: Sequence[str]) -> list[str]:
    """The statement of what was run, first in tables.md and report.html."""
    lines = [
        f"Scene {scene.name}; pipes {', '.join(pipes)}; {_seed_text(seeds)}; "
        f"methods {', '.join(paper.LABELS.get(m, m) for m in methods)}.",
        f"Budget: {steps:,} environment steps per run for every method "
        f"(the paper: {PAPER_STEPS:,}).",
        f"Machine: {os.cpu_count()} CPU cores, {platform.processor() or platform.machine()}.",
    ]
    lines.append(settings_text())
    if unavailable:
        lines.append("Not available (not registered in fpro.methods.registry): "
                     + ", ".join(unavailable) + ".")
    return lines


def _ordered(names: set[str], first: Sequence[str]) -> list[str]:
    return [n for n in first if n in names] + sorted(names - set(first))


def write_store_outputs(out: Path, scene: Scene, steps: int, requested: Sequence[str] = (),
                        unavailable: Sequence[str] = ()) -> list[Path]:
    """results.csv, tables.md, figures and report.html of every result in the store
    ``out``; the ``requested`` methods are listed too (``unavailable`` ones as n/a). One
    process at a time reads the store and writes (the last writer sees every result)."""
    with held(Path(out) / OUTPUTS_LOCK):
        stored = load_store(out, scene.digest, steps, scene.name)
        return _write_stored(out, scene, steps, requested, unavailable, stored)


def _write_stored(out: Path, scene: Scene, steps: int, requested: Sequence[str],
                  unavailable: Sequence[str], stored: dict[Key, MethodResult]) -> list[Path]:
    methods = _ordered({m for m, _, _ in stored} | set(requested), ALL_METHODS)
    pipes = _ordered({p for _, p, _ in stored}, list(scene.tasks))
    seeds = sorted({k for _, _, k in stored})
    results = [stored[key] for key in sorted(stored, key=lambda k: (
        methods.index(k[0]), pipes.index(k[1]), k[2]))]  # fmt: skip
    return write_outputs(out, scene, steps, methods, pipes, seeds, unavailable, results)


def write_outputs(out: Path, scene: Scene, steps: int, methods: Sequence[str],
                  pipes: Sequence[str], seeds: Sequence[int], unavailable: Sequence[str],
                  results: Sequence[MethodResult]) -> list[Path]:
    """results.csv, tables.md, the PNGs and report.html, rendered first, then written."""
    from fpro.bench import figures, tables, verdicts

    lines = preamble(scene, steps, methods, pipes, seeds, unavailable)
    with_paper = tables.paper_comparable(scene.name, pipes)
    all_tables = tables.tables(results, methods, pipes, unavailable, with_paper)
    if "fpro" in methods:
        all_tables.append(verdicts.claims_table(results, pipes))
    best = figures.best_runs(results)
    images: list[tuple[str, bytes]] = []
    for m in methods:
        runs = [best[(m, p)] for p in pipes if (m, p) in best]
        if runs:
            images.append((f"layout_{m}.png", figures.layout_png(
                runs, scene, f"{paper.LABELS.get(m, m)} on {scene.name}")))
    shown = [m for m in methods if m not in unavailable]
    if best:
        limits = scene.manufacturing.limits
        images.append(("curvature.png", figures.profile_png(best, shown, pipes, "kappa", limits)))
        images.append(("torsion.png", figures.profile_png(best, shown, pipes, "tau", limits)))
    learning = figures.learning_png(results, shown, pipes, steps)
    if learning is not None:
        images.append(("learning_curves.png", learning))
    files = {
        "results.csv": tables.results_csv(results).encode(),
        "tables.md": tables.tables_markdown(all_tables, "\n\n".join(lines)).encode(),
        **dict(images),
        "report.html": figures.report_html(f"fpro bench: {scene.name}", lines, all_tables,
                                           images).encode(),
    }  # fmt: skip
    written = []
    for name, data in files.items():
        atomic_write_bytes(out / name, data)
        written.append(out / name)
    return written

