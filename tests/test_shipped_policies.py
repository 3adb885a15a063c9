"""The shipped policies: one per built-in aeroengine task, loadable with weights_only=True."""

from __future__ import annotations

import pytest
import torch

from fpro.agents import load_policy
from fpro.route import shipped_policy
from fpro.scene import load_scene, scene_from_dict

TASKS = list(load_scene("aeroengine").tasks)


@pytest.mark.parametrize("pipe", TASKS)
def test_every_task_has_a_shipped_policy_trained_on_it(pipe):
    file = shipped_policy("aeroengine", pipe)
    assert file is not None, pipe
    assert file.stat().st_size < 1_000_000  # small
    torch.load(file, weights_only=True)  # loads without unpickling code
    policy = load_policy(file)
    assert policy.identity["scene"] == "aeroengine" and policy.identity["task"] == pipe
    # fpro route refuses a policy whose task fingerprint differs from the scene's
    assert policy.identity["task_fingerprint"] == load_scene("aeroengine").task_fingerprint(pipe)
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


def test_router_only_settings_leave_the_task_fingerprint_alone():
    scene = load_scene("aeroengine")
    data = scene.spec.model_dump(mode="json")
    base = scene.task_fingerprint("Pipe-1")
    data["manufacturing"]["torsion_ratio_max"] = 3.0
    data["manufacturing"]["axes"]["chatter"]["max_reversals"] = 5
    assert scene_from_dict(data, file="a.yaml").task_fingerprint("Pipe-1") == base
    data["manufacturing"]["R_min_mm"] = 120.0  # the policy's node ranges change
    assert scene_from_dict(data, file="a.yaml").task_fingerprint("Pipe-1") != base
