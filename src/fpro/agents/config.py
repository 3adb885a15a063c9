"""One typed configuration object for FPRO-PPO training (paper Table 1, Section 3.3.2).

Table 1 values are the defaults where they apply: 4,000,000 training steps, 2 hidden
layers of 128, Adam with learning rate 3e-4, gamma 0.95, clip ratio 0.15 and noise
amplitude alpha = 0.01. The 64 steps per episode are the environment's truncation.

Table 1's "batch size 64" is read as a minibatch (docs/equations.md, "Table 1: batch size").
The learner defaults were chosen by measured sample efficiency (docs/training.md,
docs/benchmarks.md): ``num_envs = 32`` rows x ``rollout_steps`` = the task's horizon
(every row's first episode runs to its end), minibatches of 1,024 for 8 epochs, rewards
divided by the running spread of the discounted return (``norm_reward``), no value clip,
and the actor's and the critic's gradients clipped separately, so the critic's larger
gradient does not scale the actor's step down. ``init_log_std = -1`` (sigma = 0.37 in
action units); one torch thread was the fastest beside the environment's numba kernels on
2 cores.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Algo = Literal["fpro", "fpro-n", "fpro-r"]

#: The ablations of the paper's Table 3 as switches: FPRO-N drops the noise injection,
#: FPRO-R the stage bonus of the reward (the environment's ``stage_bonus``).
ALGO_SWITCHES: dict[str, dict[str, bool]] = {
    "fpro": {"noise_injection": True, "stage_bonus": True},
    "fpro-n": {"noise_injection": False, "stage_bonus": True},
    "fpro-r": {"noise_injection": True, "stage_bonus": False},
}


class PPOConfig(BaseModel):
    """Hyper-parameters of FPRO-PPO; every field is validated and documented."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # Budget and batching (Table 1: 4,000,000 steps; "batch size 64", see module docstring).
    total_steps: int = Field(4_000_000, gt=0, description="environment steps to train for")
    num_envs: int = Field(32, gt=0, description="episodes stepped together (batch rows)")
    rollout_steps: int | None = Field(
        None, gt=0, description="steps per row per update; None: the task's episode horizon"
    )
    minibatch_size: int = Field(1024, gt=0, description="samples per gradient step")
    update_epochs: int = Field(8, gt=0, description="passes over each rollout")

    # Network (Table 1: 2 hidden layers of 128) and optimiser (Adam, 3e-4).
    hidden_sizes: tuple[int, ...] = Field((128, 128), min_length=1)
    critic_hidden_sizes: tuple[int, ...] | None = Field(
        None, min_length=1, description="the critic's hidden layers (None: hidden_sizes)"
    )
    learning_rate: float = Field(3e-4, gt=0)
    anneal_lr: bool = Field(True, description="linear decay of the learning rate to zero")
    init_log_std: float = Field(-1.0, description="initial log sigma of the Gaussian policy")

    # PPO objective (Table 1: gamma 0.95, clip 0.15).
    gamma: float = Field(0.95, gt=0, le=1)
    gae_lambda: float = Field(0.95, ge=0, le=1)
    discount: Literal["step", "duration"] = Field(
        "duration",
        description="step: gamma per action; duration: gamma per full step of the "
        "environment's info['duration'] (the routing core: per s_max of pipe), so that "
        "short steps do not postpone a failure (measured: routes crept at 1 mm steps)",
    )
    clip_coef: float = Field(0.15, gt=0)
    clip_vloss: bool = Field(
        False, description="clip the value change by clip_coef (in scaled reward units)"
    )
    norm_reward: bool = Field(
        True, description="divide rewards by the running std of the discounted return"
    )
    vf_coef: float = Field(0.5, ge=0)
    ent_coef: float = Field(0.0, ge=0)
    max_grad_norm: float = Field(
        0.5, gt=0, description="gradient norm clip, applied to actor and critic separately"
    )
    norm_adv: bool = True
    target_kl: float | None = Field(None, gt=0, description="stop the epochs early above it")
    bootstrap_truncated: bool = Field(
        True, description="add gamma*V(final obs) to the reward of time-limit truncations"
    )

    # Section 3.3.2: z ~ U(-alpha, alpha) added to the policy mean (FPRO-N switches it off).
    noise_injection: bool = True
    noise_alpha: float = Field(0.01, ge=0, description="Table 1 noise amplitude alpha")
    # The stage-guided reward (Eq. 35-36); passed to the environment (FPRO-R switches it off).
    stage_bonus: bool = True

    norm_obs: bool = Field(False, description="running mean/std observation normaliser")
    async_rollout: bool = Field(
        False, description="collect the next rollout in a second process while the update "
        "runs, with the policy before that update (a one-update policy lag; Linux only, "
        "in line elsewhere; docs/training.md)",
    )  # fmt: skip

    # Book-keeping.
    seed: int = Field(0, ge=0)
    eval_interval: int = Field(1, gt=0, description="updates between deterministic evaluations")
    eval_episodes: int = Field(1, gt=0, description="episodes per deterministic evaluation")
    checkpoint_interval: int = Field(5, gt=0, description="updates between checkpoints")
    torch_threads: int = Field(
        1, gt=0, description="torch intra-op threads (1 measured fastest beside the env's numba)"
    )
    update_threads: int | None = Field(
        None, gt=0, description="torch threads of the update alone, where the environment "
        "waits (None: torch_threads); more than 1 pays only without OMP_WAIT_POLICY=PASSIVE "
        "(docs/training.md, Threads)",
    )  # fmt: skip

    @model_validator(mode="after")
    def _check_batch(self) -> PPOConfig:
        if self.rollout_steps is not None and self.minibatch_size > self.batch_size:
            raise ValueError(
                f"minibatch_size ({self.minibatch_size}) exceeds the rollout batch "
                f"num_envs*rollout_steps ({self.batch_size})"
            )
        return self

    @classmethod
    def for_algo(cls, algo: Algo, **overrides: object) -> PPOConfig:
        """The configuration of ``fpro``, ``fpro-n`` or ``fpro-r`` with ``overrides``."""
        if algo not in ALGO_SWITCHES:
            raise ValueError(f"unknown algo {algo!r}; choose one of {sorted(ALGO_SWITCHES)}")
        return cls(**{**ALGO_SWITCHES[algo], **overrides})

    @property
    def algo(self) -> str:
        """The paper's name of this variant (``fpro``, ``fpro-n``, ``fpro-r`` or ``custom``)."""
        mine = {"noise_injection": self.noise_injection, "stage_bonus": self.stage_bonus}
        for name, switches in ALGO_SWITCHES.items():
            if switches == mine:
                return name
        return "custom"

    def with_horizon(self, horizon: int) -> PPOConfig:
        """This config with ``rollout_steps`` set to ``horizon`` where it is None."""
        if self.rollout_steps is not None:
            return self
        return self.model_copy(update={"rollout_steps": int(horizon)})

    @property
    def batch_size(self) -> int:
        """Samples per update: ``num_envs * rollout_steps`` (set by ``with_horizon``)."""
        if self.rollout_steps is None:
            raise ValueError("rollout_steps is not set yet; call with_horizon(task horizon)")
        return self.num_envs * self.rollout_steps

    @property
    def num_updates(self) -> int:
        """Updates needed to reach ``total_steps`` (the last one may overshoot)."""
        return -(-self.total_steps // self.batch_size)
