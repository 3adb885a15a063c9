"""Cartesian NURBS routers of Section 4.2: SLPR (cubic, maximum-curvature penalty) and
m-SLPR (quartic, C^3, Eq. 11 penalty), trained with PPO.

>>> from fpro.methods.cartesian import SplineRouterConfig, SplineRoutingCore
>>> core = SplineRoutingCore("simple", "S-1", 64, SplineRouterConfig.m_slpr())
>>> obs = core.reset()                                   # (64, core.obs_dim) float32

The comparison methods (``MethodFn``) are in ``fpro.methods.cartesian.methods``
(``run_slpr``, ``run_m_slpr``; they import torch, so this package does not import them).
``fpro.methods.registry`` lines::

    "slpr": lazy("fpro.methods.cartesian.methods", "run_slpr"),
    "m-slpr": lazy("fpro.methods.cartesian.methods", "run_m_slpr"),
"""

from fpro.methods.cartesian.config import SplineRewardConfig, SplineRouterConfig
from fpro.methods.cartesian.core import SplineEpisode, SplineRoutingCore
from fpro.methods.cartesian.nurbs import CurveSamples, NurbsCurve

__all__ = [
    "CurveSamples",
    "NurbsCurve",
    "SplineEpisode",
    "SplineRewardConfig",
    "SplineRouterConfig",
    "SplineRoutingCore",
]
