"""The Frenet routing environment of Section 3.3 (batched core, Gymnasium and SB3 fronts).

>>> from fpro.env import BatchedRoutingCore, EnvConfig
>>> core = BatchedRoutingCore("simple", "S-1", num_envs=256, config=EnvConfig())
>>> obs = core.reset()                                   # (256, core.obs_dim) float32

Importing this package registers the Gymnasium id ``fpro/FrenetRouting-v0``
(``gymnasium.make("fpro/FrenetRouting-v0", scene="aeroengine", pipe="Pipe-1")``, and
``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` for the batched
front) when Gymnasium is installed (the ``rl`` extra).
"""

from fpro.env.config import EnvConfig, RewardConfig
from fpro.env.core import BatchedRoutingCore
from fpro.env.episode import EpisodeResult

ENV_ID = "fpro/FrenetRouting-v0"

__all__ = ["ENV_ID", "BatchedRoutingCore", "EnvConfig", "EpisodeResult", "RewardConfig"]


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # the core works without the rl extra
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="fpro.env.gym:FrenetRoutingEnv",
            vector_entry_point="fpro.env.gym:FrenetRoutingVectorEnv",
        )


_register()
