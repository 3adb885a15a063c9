"""Small layout scenes (resolution 10, two short pipes, no obstacle near the routes)."""

from __future__ import annotations

import pytest

from fpro.scene import load_field, scene_from_dict

BOUNDS = {"min": [0, 0, 0], "max": [600, 500, 300]}


def two_pipe_scene(c: list[float], d: list[float], c_dir: list[float], d_dir: list[float],
                   **top: object) -> dict:  # fmt: skip
    """P-1 runs straight along x at y = 250, z = 150; P-2 joins C and D."""
    return {
        "name": "layout-test", "bounds": BOUNDS, "resolution": 10,
        "obstacles": [{"type": "sphere", "name": "ball", "position": [520, 420, 40],
                       "radius": 20}],
        "ports": [
            {"name": "A", "position": [20, 250, 150], "direction": [1, 0, 0]},
            {"name": "B", "position": [580, 250, 150], "direction": [-1, 0, 0]},
            {"name": "C", "position": c, "direction": c_dir},
            {"name": "D", "position": d, "direction": d_dir},
        ],
        "pipes": [{"name": "P-1", "start": "A", "target": "B"},
                  {"name": "P-2", "start": "C", "target": "D"}],
        "manufacturing": {"bend_reversal": True},
        **top,
    }  # fmt: skip


@pytest.fixture(name="two_pipe_scene")
def _two_pipe_scene_fixture():
    """:func:`two_pipe_scene`, for the tests (conftest is no module they can import)."""
    return two_pipe_scene


@pytest.fixture(scope="module")
def two_pipe_scene_module():
    """:func:`two_pipe_scene` for module-scoped fixtures."""
    return two_pipe_scene


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FPRO_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "fpro-cache"))


@pytest.fixture(scope="module")
def crossing():
    """P-2 crosses P-1 across y, its axis 15 mm above P-1's: straight routes overlap."""
    scene = scene_from_dict(two_pipe_scene([300, 20, 165], [300, 480, 165], [0, 1, 0],
                                           [0, -1, 0]))  # fmt: skip
    return scene, load_field(scene, use_cache=False)


@pytest.fixture(scope="module")
def boxed_in():
    """P-2 rises 140 mm straight through P-1's straight route: too short to bend around
    it, so only a rip-up of P-1 delivers both."""
    scene = scene_from_dict(two_pipe_scene([300, 250, 80], [300, 250, 220], [0, 0, 1],
                                           [0, 0, -1]))  # fmt: skip
    return scene, load_field(scene, use_cache=False)
