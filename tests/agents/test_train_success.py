"""The learner's defaults reach a raw success by themselves on an easy task."""

from __future__ import annotations

import pytest

from fpro.agents import PPOConfig, train
from fpro.scene import scene_from_dict

pytestmark = pytest.mark.slow

#: An empty box; the pipe leaves A along +x and must enter G from below: one 90 degree
#: turn, 450 mm of pipe (the environment tests' open scene).
OPEN_TURN = {
    "name": "open",
    "bounds": {"min": [0, 0, 0], "max": [600, 400, 300]},
    "resolution": 10,
    "ports": [
        {"name": "A", "position": [50, 150, 150], "direction": [1, 0, 0]},
        {"name": "G", "position": [400, 350, 150], "direction": [0, -1, 0]},
    ],
    "pipes": [{"name": "turn", "start": "A", "target": "G"}],
}


def test_a_short_training_run_routes_the_pipe_into_its_port(tmp_path):
    messages: list[str] = []
    # measured: the first success at 577 k steps (seed 0), so 800 k leaves a margin
    result = train(scene_from_dict(OPEN_TURN, file="open.yaml"), "turn",
                   PPOConfig(total_steps=800_000, torch_threads=1, seed=0), tmp_path,
                   progress=False, notify=messages.append)  # fmt: skip
    assert any(m.startswith("guide route") for m in messages)
    best = result.best_episode
    assert best["success"] and best["l_align"] < 0.05 and best["cfi"]
    assert best["end_angle_error_deg"] <= 5.0 and best["mvr_percent"] == 0.0
