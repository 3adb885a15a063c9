"""Search a feasible route for each task of a scene and store it for test_aeroengine.py.

Not a test: run ``.venv/bin/python tests/scene/find_routes.py [Pipe-3 ...]`` after changing
the built-in engine. A route is Hermite nodes (s, kappa, tau) with kappa = tau = 0 at both
ends and a start frame (T = start port direction, N turned by theta). Seeded differential
evolution over theta, segment lengths and interior nodes (kappa, tau within Eq. 20)
minimises the end position and tangent errors plus a clearance penalty; least squares then
closes the ends. Only routes that pass ``route_problems`` are written.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy.optimize import differential_evolution, least_squares
from test_aeroengine import ROUTES, route_problems

from fpro.geometry.frenet import integrate_profile, rotate_frame_about_tangent
from fpro.scene import PipeTask, load_field, load_scene

N_SEGMENTS = 7
SEGMENT_MM = (25.0, 260.0)
MARGIN_MM = 2.0  # extra clearance demanded by the search, so the re-check has slack
SAMPLE_MM = 6.0
GOOD_ENOUGH = 0.3  # DE cost at which least squares takes over


def base_frame(direction: np.ndarray) -> np.ndarray:
    t = direction / np.linalg.norm(direction)
    helper = np.array([0.0, 0.0, 1.0]) if abs(t[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    n = np.cross(helper, t)
    n /= np.linalg.norm(n)
    return np.array([t, n, np.cross(t, n)])


class Problem:
    def __init__(self, scene, field, task: PipeTask) -> None:
        self.scene, self.field, self.task = scene, field, task
        self.frame0 = base_frame(task.start.direction)
        lim = scene.manufacturing.limits
        m = N_SEGMENTS - 1
        self.bounds = (
            [(-np.pi, np.pi)]
            + [SEGMENT_MM] * N_SEGMENTS
            + [lim.kappa_range] * m
            + [lim.tau_range] * m
        )

    def route(self, x: np.ndarray) -> dict:
        m = N_SEGMENTS - 1
        theta, lengths = x[0], x[1 : 1 + N_SEGMENTS]
        kappa = np.concatenate([[0.0], x[1 + N_SEGMENTS : 1 + N_SEGMENTS + m], [0.0]])
        tau = np.concatenate([[0.0], x[1 + N_SEGMENTS + m :], [0.0]])
        s = np.concatenate([[0.0], np.cumsum(lengths)])
        frame = rotate_frame_about_tangent(self.frame0, theta)
        return {"s": s, "kappa": kappa, "tau": tau, "frame": frame}

    def residuals(self, x: np.ndarray) -> np.ndarray:
        r = self.route(x)
        _, xyz, frames, _, _ = integrate_profile(
            r["s"], r["kappa"], r["tau"], self.task.start.position, r["frame"], SAMPLE_MM
        )
        pos = (xyz[-1] - self.task.target.position) / 10.0
        ang = (frames[-1, 0] + self.task.target.direction) / 0.05
        short = self.task.radius + MARGIN_MM - self.field.distance(xyz)
        pen = np.sqrt(np.sum(np.maximum(short, 0.0) ** 2)) / 3.0
        length = 0.02 * r["s"][-1] / self.task.port_distance
        return np.concatenate([pos, ang, [pen, length]])

    def cost(self, x: np.ndarray) -> float:
        return float(np.sum(self.residuals(x) ** 2))


def search(scene, field, task: PipeTask, seed: int) -> dict | None:
    prob = Problem(scene, field, task)
    de = differential_evolution(
        prob.cost,
        prob.bounds,
        seed=seed,
        maxiter=250,
        popsize=12,
        tol=1e-8,
        polish=False,
        callback=lambda intermediate_result: intermediate_result.fun < GOOD_ENOUGH,
    )
    lo = np.array([b[0] for b in prob.bounds])
    hi = np.array([b[1] for b in prob.bounds])
    lo[0], hi[0] = -4 * np.pi, 4 * np.pi
    fit = least_squares(prob.residuals, np.clip(de.x, lo, hi), bounds=(lo, hi), xtol=1e-12)
    route = {k: np.asarray(v).tolist() for k, v in prob.route(fit.x).items()}
    problems = route_problems(scene, field, task, route)
    print(
        f"  seed {seed}: DE cost {de.fun:.3g}, LSQ cost {fit.cost:.3g}, "
        f"length {route['s'][-1]:.0f} mm, problems {problems}"
    )
    return None if problems else route


def main(names: list[str]) -> None:
    scene = load_scene("aeroengine")
    field = load_field(scene)
    stored = json.loads(ROUTES.read_text()) if ROUTES.exists() else {}
    for name in names or list(scene.tasks):
        task = scene.tasks[name]
        print(f"{name}: ports {task.port_distance:.0f} mm apart")
        for seed in range(8):
            route = search(scene, field, task, seed)
            if route is not None:
                stored[name] = route
                ROUTES.write_text(json.dumps(stored, indent=1) + "\n")
                break


if __name__ == "__main__":
    main(sys.argv[1:])
