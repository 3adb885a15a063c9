"""Shared fixtures of the baseline tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from fpro.env.core import BatchedRoutingCore


@pytest.fixture(scope="session")
def random_return() -> Callable[..., float]:
    """``random_return(pipe, episodes=256, seed=0)``: mean return of uniform random actions
    in [-1, 1]^4 on the ``simple`` scene (the baseline a short training run must beat)."""

    def measure(pipe: str, episodes: int = 256, seed: int = 0) -> float:
        core = BatchedRoutingCore("simple", pipe, 64)
        core.reset(seed=seed)
        rng = np.random.default_rng(seed)
        returns: list[float] = []
        while len(returns) < episodes:
            *_, info = core.step(rng.uniform(-1.0, 1.0, (64, 4)))
            returns += info["episode_return"][info["done"]].tolist()
        return float(np.mean(returns[:episodes]))

    return measure
