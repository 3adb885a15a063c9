"""SLPR and m-SLPR: a short PPO run on ``simple`` routes better than a random policy."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from fpro.methods.cartesian.config import SplineRouterConfig
from fpro.methods.cartesian.core import SplineRoutingCore
from fpro.methods.cartesian.methods import ROUTE_FILE, run_m_slpr, run_slpr
from fpro.methods.registry import MethodResult
from fpro.scene import load_field, load_scene

pytestmark = pytest.mark.slow

STEPS = 30_000


def random_policy_return(scene, field, config: SplineRouterConfig) -> tuple[float, float]:
    """Mean return and success rate of uniform random actions over 256 episodes."""
    core = SplineRoutingCore(scene, "S-1", 256, config, 0, field=field)
    rng = np.random.default_rng(0)
    for _ in range(config.n_free):
        _, _, _, _, info = core.step(rng.uniform(-1.0, 1.0, (256, 4)))
    assert info["done"].all()
    return float(info["episode_return"].mean()), float(info["success"].mean())


@pytest.mark.parametrize(
    ("run", "config"),
    [(run_slpr, SplineRouterConfig.slpr()), (run_m_slpr, SplineRouterConfig.m_slpr())],
    ids=["slpr", "m-slpr"],
)
def test_short_run_on_simple_beats_a_random_policy(tmp_path, run, config):
    scene = load_scene("simple")
    field = load_field(scene)
    random_return, random_success = random_policy_return(scene, field, config)
    assert random_success < 0.5  # the task is not solved by chance

    result = run(scene, "S-1", 0, STEPS, tmp_path)
    assert isinstance(result, MethodResult) and result.steps >= STEPS
    m = result.metrics
    # measured (seeds 0-2): random about -17 (SLPR) / -25 (m-SLPR), trained above 0
    assert m["return"] > random_return + 10.0
    assert m["cfi"] and m["success"]
    assert m["end_position_error_mm"] < 1e-6 and m["end_angle_error_deg"] < 1e-6

    # the route as every other row: 1 mm samples from the start to the target port
    task = scene.tasks["S-1"]
    np.testing.assert_allclose(np.diff(result.s[:-1]), 1.0)
    assert result.s[-1] == pytest.approx(m["pl_mm"])
    assert result.xyz.shape == (len(result.s), 3) == (len(result.kappa), 3)
    np.testing.assert_allclose(result.xyz[[0, -1]], [task.start.position, task.target.position],
                               atol=1e-6)  # fmt: skip
    assert not np.asarray(field.collides(result.xyz, task.radius)).any()
    assert result.path is None and result.refined is None

    # learning curve and route files
    with result.progress_csv.open() as handle:
        rows = list(csv.DictReader(handle))
    assert {"steps", "mean_return"} <= set(rows[0]) and int(rows[-1]["steps"]) >= STEPS
    assert (tmp_path / ROUTE_FILE).is_file()
