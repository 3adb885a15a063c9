"""SAC and TD3 from SB3 on the routing MDP: a short run on ``simple`` beats a random policy,
the kept policy is the best evaluated one, and the result has raw and refined metrics."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import torch
from stable_baselines3 import SAC

from fpro.env.core import BatchedRoutingCore
from fpro.methods.sb3 import BEST_MODEL_FILE, SB3Config, SB3Method
from fpro.scene import load_scene

pytestmark = pytest.mark.slow

#: Short runs: 8 rows, one gradient step per vector step, updates after 1,000 steps.
SHORT = SB3Config(n_envs=8, learning_starts=1_000, gradient_steps=1, eval_interval=1_000)
#: (steps, config) per algorithm: SAC learns S-1 within 8k steps on minibatches of 128;
#: TD3 needs its 256 (with 128 its training return dips back to random mid-run).
RUNS = {"sac": (8_000, SHORT.model_copy(update={"batch_size": 128})), "td3": (10_000, SHORT)}
MARGIN = 2.0  # return units; the random policy's mean is ~5 with a standard error of ~0.2


def _rows(path) -> list[dict[str, float]]:
    with open(path, newline="") as handle:
        return [{k: float(v) if v else math.nan for k, v in row.items()}
                for row in csv.DictReader(handle)]  # fmt: skip


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_short_run_on_simple_improves_on_a_random_policy(algo, tmp_path, random_return):
    scene = load_scene("simple")
    baseline = random_return("S-1")
    steps, config = RUNS[algo]
    result = SB3Method(algo, config)(scene, "S-1", 0, steps, tmp_path)
    rows = _rows(result.progress_csv)
    late = np.mean([r["mean_return"] for r in rows[-3:]])
    best = max(r["eval_return"] for r in rows)
    print(f"{algo}: random {baseline:.2f}, late training return {late:.2f}, best eval {best:.2f}")
    # learning: the stochastic training episodes themselves beat random by the margin
    assert late > baseline + MARGIN
    assert best > baseline + MARGIN
    # the kept policy is the best evaluated one (not the last), routed again for the result
    assert result.metrics["l_align"] == pytest.approx(rows[-1]["best_l_align"], rel=1e-6)
    assert result.metrics["pl_mm"] == pytest.approx(rows[-1]["best_pl_mm"], rel=1e-6)
    assert result.steps == steps and result.method == algo
    assert result.s.shape == result.kappa.shape == result.tau.shape == (len(result.xyz),)
    assert np.all(np.diff(result.s) > 0) and np.max(np.diff(result.s)) <= 1.0 + 1e-9
    assert result.s[-1] == pytest.approx(result.metrics["pl_mm"], rel=1e-9)
    refined = result.refined
    assert refined is not None and {"closed", "pl_mm", "collision_free", "mvr_percent"} <= set(
        refined
    )
    assert (tmp_path / BEST_MODEL_FILE).is_file()


def test_best_model_file_reloads_the_kept_sac_policy(tmp_path):
    scene = load_scene("simple")
    config = SHORT.model_copy(update={"eval_interval": 500})
    threads = torch.get_num_threads()
    result = SB3Method("sac", config)(scene, "S-1", 1, 2_000, tmp_path)
    assert torch.get_num_threads() == threads  # restored after the run
    model = SAC.load(tmp_path / BEST_MODEL_FILE, device="cpu")
    core = BatchedRoutingCore(scene, "S-1", 1)
    (episode,) = core.rollout_paths(lambda obs: model.predict(obs, deterministic=True)[0], 1)
    assert episode.metrics["l_align"] == pytest.approx(result.metrics["l_align"], rel=1e-6)
