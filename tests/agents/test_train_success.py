"""The learner's defaults reach a raw success by themselves on the ``simple`` scene."""

from __future__ import annotations

import numba
import pytest

from fpro.agents import PPOConfig, train

pytestmark = pytest.mark.slow


@pytest.fixture
def one_numba_thread():
    """The guide route's search depends on the numba thread count (docs/benchmarks.md), so
    the test pins it: the budget below was measured with one thread."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def test_a_short_training_run_routes_s2_into_its_port(tmp_path, one_numba_thread):
    """S-2 arches over the block between its two parts (simple.yaml): a 600 mm pipe that
    rises 100 mm above its ports and enters D from below."""
    messages: list[str] = []
    # measured (seed 0, one numba thread): the first raw success at 0.50 M steps
    result = train("simple", "S-2", PPOConfig(total_steps=1_000_000, torch_threads=1, seed=0),
                   tmp_path, progress=False, notify=messages.append)  # fmt: skip
    assert any(m.startswith("guide route") for m in messages)
    best = result.best_episode
    assert best["success"] and best["l_align"] < 0.05 and best["cfi"]
    assert best["end_angle_error_deg"] <= 5.0 and best["mvr_percent"] == 0.0
