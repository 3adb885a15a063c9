"""The bench loop: every method x pipe x seed, resumable, one progress display.

Each run writes ``OUT/runs/<method>/<pipe>/seed<k>/result.json`` (``fpro.bench.store``)
when it has finished; a later invocation skips those runs. After the runs: ``results.csv``,
``tables.md``, the figures and ``report.html`` in ``OUT`` (``fpro.bench.tables``,
``fpro.bench.figures``), built from every stored result of the requested methods.

Budget: the paper trains 4 M steps per run; on a 2-core machine the off-policy methods
take hours per run at that budget, so the default bench runs every method at
``DEFAULT_STEPS`` (``--paper-budget`` for 4 M). Every method gets the same budget and seeds.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from fpro.bench import paper
from fpro.bench.store import RESULT_FILE, load_result, read_document, save_result
from fpro.errors import FproError, InputError
from fpro.io import atomic_write_bytes
from fpro.methods.registry import METHODS, MethodResult
from fpro.scene import Scene, load_scene

#: The paper's methods (Tables 2-3) plus the search reference, in the default order.
ALL_METHODS = ("fpro", "fpro-n", "fpro-r", "sac", "td3", "ppg", "slpr", "m-slpr", "search")
#: The default bench's stated budget per run (environment steps), the same for every method.
DEFAULT_STEPS = 500_000
#: The paper's budget (Table 1).
PAPER_STEPS = 4_000_000

Notify = Callable[[str], None]

#: The methods' stated settings (the defaults of PPOConfig, SB3Config and PPGConfig).
SETTINGS = (
    "Settings: FPRO rows: PPOConfig (Table 1; 256 rows x 64 steps per update, minibatches of "
    "2,048, 5 epochs). SAC, TD3: Stable-Baselines3 with 2 x 128 networks, lr 3e-4, gamma "
    "0.95, 16 rows, 2 gradient steps of 256 per vector step (one per 8 environment steps), "
    "updates after 5,000 steps, SAC entropy auto-tuned from 0.1, TD3 action noise 0.1. "
    "PPG: FPRO-PPO's policy phase without noise injection, an auxiliary phase every 8 "
    "iterations (6 epochs, beta_clone 1). Best deterministic policy kept (success, l_align, PL)."
)


@dataclass(frozen=True)
class BenchSpec:
    """What to run: ``scene`` (built-in name or file), methods, pipes (None: every task of
    the scene), seeds 0..seeds-1, the step budget per run, the output folder."""

    scene: str
    out: Path
    methods: tuple[str, ...] = ALL_METHODS
    pipes: tuple[str, ...] | None = None
    seeds: int = 3
    steps: int = DEFAULT_STEPS


@dataclass
class BenchOutcome:
    """What a bench invocation did and wrote."""

    results: list[MethodResult]
    ran: list[tuple[str, str, int]] = field(default_factory=list)
    skipped: list[tuple[str, str, int]] = field(default_factory=list)
    unavailable: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def run_dir(out: Path, method: str, pipe: str, seed: int) -> Path:
    return Path(out) / "runs" / method / pipe / f"seed{seed}"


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
    if spec.steps < 1:
        raise InputError("must be at least 1", field="--steps", value=spec.steps)
    methods = list(dict.fromkeys(spec.methods))
    unavailable = [m for m in methods if m not in METHODS]
    return methods, list(dict.fromkeys(pipes)), unavailable


def _stored(file: Path, scene: Scene, budget: int) -> MethodResult:
    doc = read_document(file)
    if doc.get("scene_digest") != scene.digest or doc.get("budget") != budget:
        same = "the same" if doc.get("scene_digest") == scene.digest else "another"
        raise FproError(
            f"{file}: was run on {same} scene ({doc.get('scene')!r}) with --steps "
            f"{doc.get('budget')}, not {scene.name!r} with --steps {budget}; use another --out "
            "or those settings"
        )
    return load_result(file)


def run_bench(spec: BenchSpec, *, progress: bool = True, notify: Notify | None = None
              ) -> BenchOutcome:
    """Run what is missing, then write results.csv, tables.md, the figures, report.html."""
    import rich.progress as rp

    scene = load_scene(spec.scene)
    methods, pipes, unavailable = check_spec(spec, scene)
    out = Path(spec.out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", field="--out", value=str(out))
    plan = [(m, p, k) for m in methods if m not in unavailable for p in pipes
            for k in range(spec.seeds)]  # fmt: skip
    outcome = BenchOutcome(results=[], unavailable=unavailable)
    # Check every stored result before running anything (a foreign folder fails at once).
    stored = {key: _stored(run_dir(out, *key) / RESULT_FILE, scene, spec.steps)
              for key in plan if (run_dir(out, *key) / RESULT_FILE).is_file()}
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
            method, pipe, seed = key
            if key in stored:
                outcome.results.append(stored[key])
                outcome.skipped.append(key)
                bar.advance(task)
                continue
            bar.update(task, description=f"{method} {pipe} seed {seed}")
            folder = run_dir(out, *key)
            folder.mkdir(parents=True, exist_ok=True)
            tick = time.perf_counter()
            result = METHODS[method](scene, pipe, seed, spec.steps, folder)
            save_result(folder, result, scene=scene.name, scene_digest=scene.digest,
                        budget=spec.steps)
            outcome.results.append(result)
            outcome.ran.append(key)
            bar.advance(task)
            say(f"{method} {pipe} seed {seed}: {_summary(result)} "
                f"({time.perf_counter() - tick:.0f} s)")
    outcome.files = write_outputs(out, scene, spec, methods, pipes, unavailable,
                                  outcome.results)  # fmt: skip
    return outcome


def _summary(r: MethodResult) -> str:
    m = r.metrics
    text = (f"PL {m.get('pl_mm', float('nan')):.1f} mm, "
            f"{'collision-free' if m.get('cfi') else 'collides'}, "
            f"MVR {m.get('mvr_percent', float('nan')):.1f} %")
    if r.refined is not None:
        text += f"; refined {'closed' if r.refined.get('closed') else 'not closed'}"
    return text


def preamble(scene: Scene, spec: BenchSpec, methods: Sequence[str], pipes: Sequence[str],
             unavailable: Sequence[str]) -> list[str]:
    """The statement of what was run, first in tables.md and report.html."""
    lines = [
        f"Scene {scene.name}; pipes {', '.join(pipes)}; seeds 0-{spec.seeds - 1}; "
        f"methods {', '.join(paper.LABELS.get(m, m) for m in methods)}.",
        f"Budget: {spec.steps:,} environment steps per run for every method "
        f"(the paper: {PAPER_STEPS:,}).",
        f"Machine: {os.cpu_count()} CPU cores, {platform.processor() or platform.machine()}.",
    ]
    lines.append(SETTINGS)
    if unavailable:
        lines.append("Not available (not registered in fpro.methods.registry): "
                     + ", ".join(unavailable) + ".")
    return lines


def write_outputs(out: Path, scene: Scene, spec: BenchSpec, methods: Sequence[str],
                  pipes: Sequence[str], unavailable: Sequence[str],
                  results: Sequence[MethodResult]) -> list[Path]:
    """results.csv, tables.md, the PNGs and report.html, rendered first, then written."""
    from fpro.bench import figures, tables

    lines = preamble(scene, spec, methods, pipes, unavailable)
    with_paper = tables.paper_comparable(scene.name, pipes)
    all_tables = tables.tables(results, methods, pipes, unavailable, with_paper)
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
    learning = figures.learning_png(results, shown, pipes, spec.steps)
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

