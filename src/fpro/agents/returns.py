"""Running scale of the rewards: divide by the standard deviation of the discounted return.

The returns of the routing reward span tens of reward units and their spread changes as the
policy learns, which leaves a value loss in raw units dominating the actor's gradient and
the value clip meaningless (docs/training.md). As ``gymnasium.wrappers.NormalizeReward``
does, the rewards of each rollout are divided by the running standard deviation of the
discounted return sum_k gamma^k r_{t-k} (not centred, so the sign of a reward is kept).
Written here rather than wrapping the environment because the statistics are part of the
training state (checkpointed, so a resumed run repeats an uninterrupted one) and are
updated once per rollout, after it, so one rollout is scaled by one constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ReturnScaler:
    """Running mean, variance and count of the discounted returns (parallel Welford)."""

    mean: float = 0.0
    var: float = 1.0
    count: float = 1e-4
    epsilon: float = 1e-8

    def update(self, values: np.ndarray) -> None:
        """Merge the statistics of ``values`` (any shape)."""
        x = np.asarray(values, np.float64).ravel()
        if x.size == 0:
            return
        b_mean, b_var, b_count = float(x.mean()), float(x.var()), float(x.size)
        delta = b_mean - self.mean
        total = self.count + b_count
        m2 = self.var * self.count + b_var * b_count + delta**2 * self.count * b_count / total
        self.mean += delta * b_count / total
        self.var = m2 / total
        self.count = total

    @property
    def scale(self) -> float:
        """The factor the rewards are multiplied by: 1 / sqrt(var + eps)."""
        return 1.0 / float(np.sqrt(self.var + self.epsilon))

    def scale_rollout(self, rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
        """Update with the rollout's discounted returns, then return ``rewards`` scaled.

        ``rewards`` and ``dones`` are (T, B); the return of a row starts at 0 with the
        rollout and restarts after each episode end.
        """
        returns = np.empty_like(rewards, dtype=np.float64)
        running = np.zeros(rewards.shape[1])
        for t in range(rewards.shape[0]):
            running = running * gamma + rewards[t]
            returns[t] = running
            running = running * (1.0 - dones[t])
        self.update(returns)
        return (rewards * self.scale).astype(rewards.dtype)

    def state_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "var": self.var, "count": self.count}

    def load_state_dict(self, state: dict[str, float]) -> None:
        self.mean, self.var, self.count = (float(state[k]) for k in ("mean", "var", "count"))
