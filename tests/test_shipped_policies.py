"""The shipped policies: one per built-in aeroengine task, loadable with weights_only=True."""

from __future__ import annotations

import pytest
import torch

from fpro.agents import load_policy
from fpro.route import shipped_policy
from fpro.scene import load_scene

TASKS = list(load_scene("aeroengine").tasks)


@pytest.mark.parametrize("pipe", TASKS)
def test_every_task_has_a_shipped_policy_trained_on_it(pipe):
    file = shipped_policy("aeroengine", pipe)
    assert file is not None, pipe
    assert file.stat().st_size < 1_000_000  # small
    torch.load(file, weights_only=True)  # loads without unpickling code
    policy = load_policy(file)
    assert policy.identity["scene"] == "aeroengine" and policy.identity["task"] == pipe
    assert file.with_suffix(".progress.csv").is_file()  # its learning curve ships beside it


def test_no_shipped_policy_for_an_unknown_task():
    assert shipped_policy("aeroengine", "Pipe-99") is None
    assert shipped_policy("simple", "S-1") is None


@pytest.mark.slow
def test_shipped_pipe_1_closes_with_a_die_program_free_of_violations():
    from fpro.route import route_pipe
    from fpro.scene import load_field

    scene = load_scene("aeroengine")
    routed = route_pipe(scene, "Pipe-1", shipped_policy("aeroengine", "Pipe-1"),
                        load_field(scene))
    metrics = routed.metrics()
    assert metrics["closed"] and metrics["collision_free"] and metrics["mvr_percent"] == 0.0
    # the closure's kappa -> 0 ramp is long enough for the die (no curvature jump)
    assert routed.program is not None
    assert routed.program.to_json()["violations"] == []
