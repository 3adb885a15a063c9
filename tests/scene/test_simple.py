"""The small built-in scene that the environment's fast tests use."""

from __future__ import annotations

import numpy as np

from fpro.scene import PipeTask


def _line(task: PipeTask, n: int = 400) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return task.start.position + t * (task.target.position - task.start.position)


def test_simple_scene_has_tasks_with_free_ports_and_blocked_lines(simple_scene, simple_field):
    assert len(simple_scene.tasks) >= 1
    for task in simple_scene.tasks.values():
        ends = np.array([task.start.position, task.target.position])
        assert not simple_field.collides(ends, task.radius).any()
        assert simple_field.collides(_line(task), task.radius).any()


def test_simple_field_matches_exact_distance_within_half_a_voxel(simple_scene, simple_field):
    rng = np.random.default_rng(1)
    lo, hi = simple_scene.bounds
    p = rng.uniform(lo, hi, size=(20000, 3))
    err = np.abs(simple_field.distance(p) - simple_scene.exact_distance(p))
    assert err.max() <= 0.5 * simple_field.spacing.max()
