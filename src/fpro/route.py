"""Route pipes end to end: seed routes, exact port closure, machine program, outputs.

For one task, seed routes come from one or both of
- ``policy``: the trained FPRO policy picks the Hermite nodes (Fig. 5,
  :func:`fpro.agents.rollout_deterministic`, plus stochastic samples);
- ``search``: the lattice A* reference (:func:`fpro.search.route_search`) turned
  into kappa/tau nodes by the centre-line fitter (:func:`fpro.geometry.fit.fit_centreline`);
no training needed.
Each seed is closed on the target port by the boundary-value refinement, which frees every
node with collision penalties in its last stage (:func:`fpro.refine.close_task`), then
shortened as a whole (:func:`fpro.refine.shorten_closed`: least squares, then SLSQP with
the closure as an equality; a pipe whose die would chatter is shortened again with the
die-tilt rows of :class:`fpro.refine.shorten.DieTilt`).
``method="auto"`` (the default) closes both seeds and delivers the shortest pipe that
closed collision-free, one whose die does not chatter before one whose die does. When no
seed closes, the shortest pipes between the ports with no obstacles
(:func:`fpro.refine.shortest_free_space`, each of its starts in turn, shortest first) are
closed among them as a last seed: they meet the ports' directions within the bending
limits, where a lattice route can be far too short (ports facing apart need a pipe of
about twice the search route's length). When that does not close either, the lattice
search is run again for a tube 15 mm (then 30, then 60 mm) thicker than the real one and
its route fitted and closed for the real tube: a lattice route hugs the obstacles, where
a pipe bent within R_min does not fit, and the wider corridor leaves room for the bends.
The delivered pipe is mapped to die trajectories
(:func:`fpro.manufacturing.program.build_program`). A pipe whose closure fails is still
delivered, with its errors and ``closed = False``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fpro.errors import FproError, InputError
from fpro.io import atomic_write_json, json_safe
from fpro.search import (
    WIDE_SEARCH_MM,
    ClosedSeed,
    closed_search_seeds,
    free_space_seed,
    miss_figure,
    shorten_seed,
)

#: Files written per pipe in ``DIR/<pipe>/``.
PATH_FILE = "path.json"
MESH_FILE = "pipe.stl"
METRICS_FILE = "metrics.json"
#: Package folder of the shipped policies: ``fpro/policies/<scene>/<pipe>.pt``.
POLICY_PACKAGE = "fpro.policies"


#: Sample spacing of the delivered pipe's exact clearance check, mm; how often a pipe
#: that the exact geometry finds touching is closed again further away, and the clearance
#: it then keeps beyond the deficit.
EXACT_SPACING_MM = 1.0
EXACT_RETRIES = 1
EXACT_RETRY_SLACK_MM = 0.25
#: Routing methods of :func:`route_pipe`.
METHODS = ("auto", "policy", "search")


@dataclass(frozen=True)
class RoutedPipe:
    """One routed pipe: the seed route's figures, the delivered (closed) pipe and its
    program. ``policy_metrics`` holds the winning seed's figures (its ``seed`` names it)."""

    name: str
    policy_metrics: dict[str, Any]
    closure: Any  # fpro.refine.ClosureResult
    program: Any  # fpro.manufacturing.program.MachineProgram | None
    program_error: str | None
    l_align: float
    wall_s: float
    #: clearance of the delivered tube to the exact obstacle geometry, mm
    #: (``Scene.exact_clearance``; the closure's own check uses the collision field)
    exact_clearance_mm: float = float("inf")

    @property
    def path(self) -> Any:
        """The delivered pipe, port to port (``PipePath``)."""
        return self.closure.path

    def metrics(self) -> dict[str, Any]:
        """``metrics.json`` of the pipe: the delivered pipe's figures, then the raw policy's."""
        closure = self.closure.metrics()
        out: dict[str, Any] = {
            "pl_mm": closure["pl_mm"],
            "collision_free": closure["collision_free"] and self.exact_clearance_mm >= 0.0,
            "exact_min_clearance_mm": self.exact_clearance_mm,
            "mvr_percent": closure["mvr_percent"],
            "l_align": self.l_align,
            "end_position_error_mm": closure["end_position_error_mm"],
            "end_angle_error_deg": closure["end_angle_error_deg"],
            "closed": closure["closed"],
            "min_clearance_mm": closure["min_clearance_mm"],
            "closure_message": self.closure.message,
            "program_error": self.program_error,
            "wall_s": self.wall_s,
        }
        out.update({f"policy_{key}": value for key, value in self.policy_metrics.items()})
        return out


def shipped_policy(scene_name: str, pipe: str) -> Path | None:
    """The policy shipped for ``pipe`` of the built-in scene ``scene_name``, if any."""
    try:
        root = resources.files(POLICY_PACKAGE) / scene_name / f"{pipe}.pt"
    except ModuleNotFoundError:
        return None
    return Path(str(root)) if root.is_file() else None


def find_policy(policy: str | Path | None, scene_name: str, pipe: str,
                required: bool = True) -> Path | None:  # fmt: skip
    """The policy file for ``pipe``: ``policy`` itself, a per-pipe file in the folder
    ``policy`` (``<pipe>.pt`` or ``<pipe>/policy.pt``), or the shipped one; with
    ``required = False`` None where no policy is given and none is shipped."""
    if policy is None:
        found = shipped_policy(scene_name, pipe)
        if found is None and not required:
            return None
        if found is None:
            raise FproError(
                f"no shipped policy for {pipe!r} of scene {scene_name!r}; train one with "
                f"`fpro train --scene {scene_name} --pipe {pipe} --out DIR` and pass --policy DIR"
            )
        return found
    policy = Path(policy)
    if policy.is_dir():
        for candidate in (policy / f"{pipe}.pt", policy / pipe / "policy.pt", policy / "policy.pt"):
            if candidate.is_file():
                return candidate
        raise InputError(f"holds no {pipe}.pt, {pipe}/policy.pt or policy.pt",
                         field="--policy", value=str(policy))
    if not policy.is_file():
        raise InputError("no such file or folder", field="--policy", value=str(policy))
    return policy


def policy_mismatch(identity: dict[str, Any], scene: Any, pipe: str, file: Path) -> str | None:
    """Why a policy trained for another task must not route ``pipe`` (None when it may):
    its task fingerprint (ports, diameter, manufacturing settings:
    ``Scene.task_fingerprint``) must match, or, for a policy saved before fingerprints, its
    task name. A policy's actions mean nothing for other ports."""
    trained = f"task {identity.get('task')!r} of scene {identity.get('scene')!r}"
    stored = identity.get("task_fingerprint")
    where = scene.name if scene.source.startswith("builtin:") else scene.source
    hint = f"train one (fpro train --scene {where} --pipe {pipe}) or pass --force"
    if stored is not None and stored != scene.task_fingerprint(pipe):
        return (f"{file}: this policy was trained for {trained}; {pipe!r} of scene "
                f"{scene.name!r} has other ports or manufacturing settings: {hint}")
    if stored is None and identity.get("task") != pipe:
        return f"{file}: this policy was trained for {trained}, not for {pipe!r}: {hint}"
    return None


#: Stochastic rollouts drawn beside the deterministic one, and how many of all the
#: candidates (best policy l_align first) the closure may try.
DEFAULT_SAMPLES = 32
DEFAULT_MAX_CLOSURES = 8


def policy_candidates(policy: Any, scene: Any, pipe: str, samples: int, seed: int) -> list[Any]:
    """The deterministic route (clip(mu)) first, then ``samples`` routes drawn from the
    policy's Gaussian, ordered collision-free first, then by l_align (Eq. 32)."""
    import torch

    from fpro.agents import rollout_deterministic
    from fpro.agents.envs import routing_core_factory, stored_guide

    (deterministic,) = rollout_deterministic(policy, scene, pipe)
    if samples <= 0:
        return [deterministic]
    env_config = policy.env_config
    guide = stored_guide(policy.identity)
    core = routing_core_factory(scene, pipe, env_config, guide)(samples, seed, True)
    generator = torch.Generator().manual_seed(seed)
    drawn = core.rollout_paths(lambda obs: policy.act(obs, False, generator), samples)
    drawn.sort(key=lambda e: (not e.metrics["cfi"], e.metrics["l_align"]))
    return [deterministic, *drawn]


def _policy_seed(scene: Any, pipe: str, policy_file: Path, field: Any, samples: int,
                 max_closures: int, seed: int, closure_config: Any,
                 force_policy: bool = False) -> ClosedSeed:  # fmt: skip
    """Close the policy's candidate routes until one closes (or the best miss)."""
    from fpro.agents import load_policy
    from fpro.refine import close_task

    task = scene.tasks[pipe]
    limits, machine = scene.manufacturing.limits, scene.manufacturing.machine
    policy = load_policy(policy_file)
    mismatch = policy_mismatch(policy.identity, scene, pipe, policy_file)
    if mismatch is not None and not force_policy:
        raise FproError(mismatch)
    candidates = policy_candidates(policy, scene, pipe, samples, seed)
    best = None
    for tried, episode in enumerate(candidates[:max(1, max_closures)], start=1):
        closure = close_task(episode.path, task, field, limits, config=closure_config,
                             machine=machine)
        miss = miss_figure(closure)
        if best is None or closure.closed or miss < best[0]:
            best = (miss, episode, closure, tried - 1)
        if closure.closed:
            break
    assert best is not None
    _, episode, closure, chosen = best
    return ClosedSeed(closure, {
        **episode.metrics,
        "seed": "policy",
        "seed_pl_mm": episode.metrics["pl_mm"],
        "deterministic_l_align": candidates[0].metrics["l_align"],
        "deterministic_cfi": candidates[0].metrics["cfi"],
        "candidate": "deterministic" if chosen == 0 else f"sample {chosen}",
        "candidates_tried": tried,
    })  # fmt: skip


def _wide_search_seeds(scene: Any, pipe: str, field: Any, config: Any, widen_mm: float,
                       search_pl_mm: float | None, failures: list[str]
                       ) -> list[ClosedSeed]:  # fmt: skip
    """The search seed of a corridor ``widen_mm`` wider than the tube (module docstring),
    closed, with the ordinary search's reference length for the report (none where the
    ordinary search found no route); a lattice without such a corridor adds its reason to
    ``failures``."""
    try:
        seeds = closed_search_seeds(scene, pipe, field, config, widen_mm=widen_mm,
                                    preferences=("length",))  # fmt: skip
    except FproError as exc:
        failures.append(f"search {widen_mm:g} mm wider: {exc}")
        return []
    reference = {} if search_pl_mm is None else {"search_pl_mm": search_pl_mm}
    wide = []
    for r in seeds:
        figures = {k: v for k, v in r.seed.items() if k != "search_pl_mm"}
        wide.append(ClosedSeed(r.closure, {**figures, **reference}))
    return wide


def _closed_seeds(scene: Any, pipe: str, policy_file: Path | None, field: Any, method: str,
                  samples: int, max_closures: int, seed: int, config: Any,
                  force_policy: bool) -> tuple[list[ClosedSeed], list[str]]:  # fmt: skip
    """Every seed of ``method`` closed and shortened; the seeds and why any is missing."""
    results: list[ClosedSeed] = []
    failures: list[str] = []
    if method in ("policy", "auto") and policy_file is not None:
        results.append(_policy_seed(scene, pipe, policy_file, field, samples, max_closures,
                                    seed, config, force_policy))  # fmt: skip
    if method in ("search", "auto"):
        try:
            results.extend(closed_search_seeds(scene, pipe, field, config))
        except FproError as exc:  # the lattice has no route: a policy seed may still do
            failures.append(f"search: {exc}")
    if method in ("search", "auto") and not any(r.closure.closed for r in results):
        references = [r.seed["search_pl_mm"] for r in results if "search_pl_mm" in r.seed]
        reference = (references or [None])[0]
        last = free_space_seed(scene, pipe, field, config, reference)
        results.extend([last] if last is not None else [])
        for widen in WIDE_SEARCH_MM:
            if any(r.closure.closed for r in results):
                break
            results.extend(_wide_search_seeds(scene, pipe, field, config, widen, reference,
                                              failures))  # fmt: skip
    if not results:
        raise FproError(f"{pipe}: no seed route: {'; '.join(failures)}")
    shortened = [ClosedSeed(shorten_seed(r.closure, scene, pipe, field, config),
                         {**r.seed, "closed_pl_mm": r.closure.path.length}) for r in results]
    return shortened, failures


def _preference(result: ClosedSeed, machine: Any) -> tuple[bool, bool, float]:
    """Sort key of closed seeds: :meth:`ClosedSeed.key`, with a closed pipe whose die
    does not chatter ahead of a shorter one whose die does (docs/manufacturing.md)."""
    from fpro.manufacturing.program import path_chatter

    failed, figure = result.key()
    chatters = not failed and not path_chatter(result.closure.path, machine).ok
    return (failed, chatters, figure)


def route_pipe(scene: Any, pipe: str, policy_file: Path | None, field: Any, *,
               method: str = "auto", samples: int = DEFAULT_SAMPLES,
               max_closures: int = DEFAULT_MAX_CLOSURES, seed: int = 0,
               closure_config: Any = None, force_policy: bool = False) -> RoutedPipe:  # fmt: skip
    """Route task ``pipe`` of ``scene`` with ``method`` (module docstring) and close it.

    ``policy``: the closure is tried on up to ``max_closures`` candidate routes
    (:func:`policy_candidates`); the first that closes is kept, else the candidate whose
    end came nearest. ``search``: the fitted search route. ``auto``: both (the policy
    only when ``policy_file`` is given), the shortest pipe that closed wins. A policy
    trained for another task is refused (:func:`policy_mismatch`) unless ``force_policy``.
    The delivered pipe's clearance is measured on the exact geometry
    (``Scene.exact_clearance``); where the field overestimated it and the pipe touches, the
    seeds are closed once more with the safety margin raised by the deficit.
    """
    from fpro.env.config import EnvConfig
    from fpro.env.reward import alignment_loss
    from fpro.manufacturing.freebend import DieLimitError
    from fpro.manufacturing.program import build_program

    if method not in METHODS:
        raise InputError(f"choose one of {', '.join(METHODS)}", field="--method", value=method)
    if pipe not in scene.tasks:
        raise InputError(f"is not a task of scene {scene.name!r} (tasks: "
                         f"{', '.join(scene.tasks)})", field="--pipe", value=pipe)
    if method == "policy" and policy_file is None:
        raise FproError(f"{pipe}: method 'policy' needs a policy (--policy)")
    from fpro.refine import ClosureConfig

    task = scene.tasks[pipe]
    start = time.perf_counter()
    config = closure_config or ClosureConfig()
    for _ in range(EXACT_RETRIES + 1):
        results, failures = _closed_seeds(scene, pipe, policy_file, field, method, samples,
                                          max_closures, seed, config, force_policy)  # fmt: skip
        best = min(results, key=lambda r: _preference(r, scene.manufacturing.machine))
        closure = best.closure
        exact = scene.exact_clearance(closure.path.sample(EXACT_SPACING_MM).xyz, task.radius,
                                      field)  # fmt: skip
        if not closure.closed or exact >= 0.0:
            break
        # the field overestimated the clearance here (trilinear interpolation at edges):
        # close again keeping further away by the deficit
        extra = EXACT_RETRY_SLACK_MM - exact
        config = config.model_copy(update={
            "safety_margin_mm": config.safety_margin_mm + extra,
            "collision_margin_mm": config.collision_margin_mm + extra})  # fmt: skip
    program, program_error = None, None
    try:
        program = build_program(closure.path, scene.manufacturing.machine,
                                scene.manufacturing.limits, name=pipe)  # fmt: skip
    except DieLimitError as exc:  # written anyway, the die saturated and flagged there
        program_error = str(exc)
        program = build_program(closure.path, scene.manufacturing.machine,
                                scene.manufacturing.limits, name=pipe,
                                allow_violations=True)  # fmt: skip
    l_align = float(alignment_loss(closure.path.end_position, closure.path.end_tangent,
                                   task.target.position, -task.target.direction,
                                   EnvConfig().s_max_mm))  # fmt: skip
    seed_metrics = {
        **best.seed,
        "seeds_tried": [
            {"seed": r.seed["seed"], "closed": r.closure.closed, "pl_mm": r.closure.path.length}
            for r in results
        ],
        "seed_failures": failures,
    }
    return RoutedPipe(pipe, seed_metrics, closure, program, program_error, l_align,
                      time.perf_counter() - start, exact)


def write_pipe(out_dir: Path, routed: RoutedPipe) -> dict[str, Path]:
    """Write ``path.json``, ``program.{csv,json,png}``, ``pipe.stl``, ``metrics.json``."""
    folder = out_dir / routed.name
    mesh = routed.path.mesh_bytes("stl", 1.0, 24)  # rendered before anything is written
    routed.path.save(folder / PATH_FILE)
    files = {"path": folder / PATH_FILE, "mesh": folder / MESH_FILE,
             "metrics": folder / METRICS_FILE}
    if routed.program is not None:
        files.update(routed.program.write(folder))
    from fpro.io import atomic_write_bytes

    atomic_write_bytes(files["mesh"], mesh)
    atomic_write_json(files["metrics"], json_safe(routed.metrics()))
    return files


def metrics_table(routed: list[RoutedPipe]) -> str:
    """The run's metrics as a fixed-width text table (one row per pipe); ``program``:
    whether the machine program is manufacturable (limits, axes, no chatter)."""
    head = (f"{'pipe':<10}{'seed':>13}{'PL mm':>9}{'CFI':>5}{'MVR %':>7}{'policy l_align':>16}"
            f"{'end mm':>9}{'end deg':>9}{'closed':>8}{'program':>9}{'time s':>8}")
    rows = [head, "-" * len(head)]
    for r in routed:
        m = r.metrics()
        rows.append(
            f"{r.name:<10}{m.get('policy_seed', ''):>13}{m['pl_mm']:>9.1f}"
            f"{'yes' if m['collision_free'] else 'no':>5}"
            f"{m['mvr_percent']:>7.1f}{m.get('policy_l_align', float('nan')):>16.3f}"
            f"{m['end_position_error_mm']:>9.3f}{m['end_angle_error_deg']:>9.3f}"
            f"{'yes' if m['closed'] else 'NO':>8}"
            f"{'ok' if r.program is not None and r.program.manufacturable else 'NO':>9}"
            f"{m['wall_s']:>8.1f}"
        )
    return "\n".join(rows)
