"""fpro: Frenet-based pipe routing optimisation (FPRO) for free-bent aeroengine pipes.

Importing fpro sets ``OMP_WAIT_POLICY=PASSIVE`` unless the variable is already set: the
OpenMP worker threads of numba's kernels and of torch otherwise busy-wait after each
parallel region and, on 2 shared cores, starve the other runtime (measured on the simple
scene under load: one rollout + update 2-10x slower). It takes effect only when set before
torch and numba's OpenMP layer load, so import ``fpro`` before ``torch``.
"""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"

#: Public names loaded on first use, so that ``import fpro`` stays light (no torch).
_LAZY = {"route_pipe": "fpro.route", "load_scene": "fpro.scene", "load_field": "fpro.scene"}


def __getattr__(name: str) -> object:
    """``fpro.route_pipe``, ``fpro.load_scene``, ``fpro.load_field`` (docs/routing.md)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fpro' has no attribute {name!r}")
