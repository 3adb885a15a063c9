"""Shared fixtures: a hand-built pipe leaving port A of the ``simple`` scene."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.program import build_program
from fpro.scene import load_scene

PROGRESS_CSV = (
    "update,steps,mean_return,success_rate,best_l_align,eval_return\n"
    "1,4096,-40.5,0.0,0.9,-38\n"
    "2,8192,-20.25,0.25,0.4,\n"
    "3,12288,-5.125,0.5,0.05,nan\n"
)


@pytest.fixture(scope="session")
def progress_text() -> str:
    """A training log in the columns of fpro.agents.trainer (a few of them)."""
    return PROGRESS_CSV


@pytest.fixture(scope="session")
def scene():
    return load_scene("simple")


def make_path(scene, name: str, port: str = "A", scale: float = 1.0) -> PipePath:
    p = scene.ports[port]
    normal = np.cross(p.direction, [0.0, 0.0, 1.0])
    normal = normal / np.linalg.norm(normal) if np.linalg.norm(normal) > 0 else [1.0, 0, 0]
    return PipePath(
        nodes_s=np.array([0.0, 60.0, 140.0, 220.0, 280.0]),
        nodes_kappa=scale * np.array([0.0, 0.006, 0.004, 0.007, 0.0]),
        nodes_tau=scale * np.array([0.0, 0.002, -0.003, 0.001, 0.0]),
        start=StartPose(p.position, p.direction, normal),
        diameter=p.diameter,
        name=name,
    )


@pytest.fixture(scope="session")
def path_a(scene) -> PipePath:
    return make_path(scene, "P-1", "A")


@pytest.fixture(scope="session")
def path_c(scene) -> PipePath:
    return make_path(scene, "P-2 <b>", "C", scale=0.5)


@pytest.fixture(scope="session")
def program_a(scene, path_a):
    return build_program(path_a, scene.manufacturing.machine, scene.manufacturing.limits)
