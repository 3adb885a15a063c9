"""Route pipes end to end: policy rollout, exact port closure, machine program, outputs.

The flow of Fig. 5 for one task: the trained FPRO policy picks the Hermite nodes
(:func:`fpro.agents.rollout_deterministic`), the route's tail is solved as a BVP so the
pipe meets the target port exactly (:func:`fpro.refine.close_task`), and the delivered
pipe is mapped to die trajectories (:func:`fpro.manufacturing.program.build_program`).
A pipe whose closure fails is still delivered, with its errors and ``closed = False``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from fpro.errors import FproError, InputError
from fpro.io import atomic_write_json

#: Files written per pipe in ``DIR/<pipe>/``.
PATH_FILE = "path.json"
MESH_FILE = "pipe.stl"
METRICS_FILE = "metrics.json"
#: Package folder of the shipped policies: ``fpro/policies/<scene>/<pipe>.pt``.
POLICY_PACKAGE = "fpro.policies"


@dataclass(frozen=True)
class RoutedPipe:
    """One routed pipe: the policy's raw route, the delivered (closed) pipe and its program."""

    name: str
    policy_metrics: dict[str, Any]
    closure: Any  # fpro.refine.ClosureResult
    program: Any  # fpro.manufacturing.program.MachineProgram | None
    program_error: str | None
    l_align: float
    wall_s: float

    @property
    def path(self) -> Any:
        """The delivered pipe, port to port (``PipePath``)."""
        return self.closure.path

    def metrics(self) -> dict[str, Any]:
        """``metrics.json`` of the pipe: the delivered pipe's figures, then the raw policy's."""
        closure = self.closure.metrics()
        out: dict[str, Any] = {
            "pl_mm": closure["pl_mm"],
            "collision_free": closure["collision_free"],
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


def find_policy(policy: str | Path | None, scene_name: str, pipe: str) -> Path:
    """The policy file for ``pipe``: ``policy`` itself, a per-pipe file in the folder
    ``policy`` (``<pipe>.pt`` or ``<pipe>/policy.pt``), or the shipped one."""
    if policy is None:
        found = shipped_policy(scene_name, pipe)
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


#: Stochastic rollouts drawn beside the deterministic one, and how many of all the
#: candidates (best policy l_align first) the closure may try.
DEFAULT_SAMPLES = 32
DEFAULT_MAX_CLOSURES = 8


def policy_candidates(policy: Any, scene: Any, pipe: str, samples: int, seed: int) -> list[Any]:
    """The deterministic route (clip(mu)) first, then ``samples`` routes drawn from the
    policy's Gaussian, ordered collision-free first, then by l_align (Eq. 32)."""
    import torch

    from fpro.agents import rollout_deterministic
    from fpro.agents.envs import routing_core_factory
    from fpro.env.config import EnvConfig

    (deterministic,) = rollout_deterministic(policy, scene, pipe)
    if samples <= 0:
        return [deterministic]
    env_config = EnvConfig.from_stored(policy.identity["env_config"])
    core = routing_core_factory(scene, pipe, env_config)(samples, seed, True)
    generator = torch.Generator().manual_seed(seed)
    drawn = core.rollout_paths(lambda obs: policy.act(obs, False, generator), samples)
    drawn.sort(key=lambda e: (not e.metrics["cfi"], e.metrics["l_align"]))
    return [deterministic, *drawn]


def route_pipe(scene: Any, pipe: str, policy_file: Path, field: Any, *,
               samples: int = DEFAULT_SAMPLES, max_closures: int = DEFAULT_MAX_CLOSURES,
               seed: int = 0, closure_config: Any = None) -> RoutedPipe:
    """Route task ``pipe`` of ``scene`` with the policy in ``policy_file``, then close it.

    The closure is tried on up to ``max_closures`` candidate routes
    (:func:`policy_candidates`); the first that closes is delivered, else the candidate
    whose end came nearest (position error + angle error in degrees, mm-for-degree).
    """
    from fpro.agents import load_policy
    from fpro.env.reward import alignment_loss
    from fpro.manufacturing.freebend import DieLimitError
    from fpro.manufacturing.program import build_program
    from fpro.refine import close_task

    if pipe not in scene.tasks:
        raise InputError(f"is not a task of scene {scene.name!r} (tasks: "
                         f"{', '.join(scene.tasks)})", field="--pipe", value=pipe)
    task = scene.tasks[pipe]
    start = time.perf_counter()
    policy = load_policy(policy_file)
    candidates = policy_candidates(policy, scene, pipe, samples, seed)
    limits, machine = scene.manufacturing.limits, scene.manufacturing.machine
    best = None
    for tried, episode in enumerate(candidates[:max(1, max_closures)], start=1):
        closure = close_task(episode.path, task, field, limits, config=closure_config,
                             machine=machine)
        miss = closure.end_position_error_mm + closure.end_angle_error_deg
        if best is None or closure.closed or miss < best[0]:
            best = (miss, episode, closure, tried - 1)
        if closure.closed:
            break
    assert best is not None
    _, episode, closure, chosen = best
    program, program_error = None, None
    try:
        program = build_program(closure.path, machine, limits, name=pipe)
    except DieLimitError as exc:
        program_error = str(exc)
    s_max = float(policy.identity.get("env_config", {}).get("s_max_mm", 20.0))
    l_align = float(alignment_loss(closure.path.end_position, closure.path.end_tangent,
                                   task.target.position, -task.target.direction, s_max))
    policy_metrics = {
        **episode.metrics,
        "deterministic_l_align": candidates[0].metrics["l_align"],
        "deterministic_cfi": candidates[0].metrics["cfi"],
        "candidate": "deterministic" if chosen == 0 else f"sample {chosen}",
        "candidates_tried": tried,
    }
    return RoutedPipe(pipe, policy_metrics, closure, program, program_error, l_align,
                      time.perf_counter() - start)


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
    atomic_write_json(files["metrics"], _json_safe(routed.metrics()))
    return files


def _json_safe(value: Any) -> Any:
    """Plain JSON types: numpy scalars and arrays converted, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def metrics_table(routed: list[RoutedPipe]) -> str:
    """The run's metrics as a fixed-width text table (one row per pipe)."""
    head = (f"{'pipe':<10}{'PL mm':>9}{'CFI':>5}{'MVR %':>7}{'policy l_align':>16}"
            f"{'end mm':>9}{'end deg':>9}{'closed':>8}{'time s':>8}")
    rows = [head, "-" * len(head)]
    for r in routed:
        m = r.metrics()
        rows.append(
            f"{r.name:<10}{m['pl_mm']:>9.1f}{'yes' if m['collision_free'] else 'no':>5}"
            f"{m['mvr_percent']:>7.1f}{m.get('policy_l_align', float('nan')):>16.3f}"
            f"{m['end_position_error_mm']:>9.3f}{m['end_angle_error_deg']:>9.3f}"
            f"{'yes' if m['closed'] else 'NO':>8}{m['wall_s']:>8.1f}"
        )
    return "\n".join(rows)
