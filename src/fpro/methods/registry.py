"""Method registry: every comparison method is a ``MethodFn`` registered by name.

A method takes ``(scene, pipe_name, seed, steps, out_dir)`` and returns a
``MethodResult`` with the raw route's metrics and, for Frenet-based methods, the metrics
after ``fpro.refine.close_task``. ``fpro bench`` runs every registered method the same way.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path

from fpro.errors import FproError
from fpro.methods.result import MethodFn, MethodResult
from fpro.scene import Scene


def _loaded(load: Callable[[], MethodFn]) -> MethodFn:
    """A ``MethodFn`` that imports its method when first called (``load``): importing the
    registry stays cheap (no torch)."""

    def run(scene: Scene, pipe: str, seed: int, steps: int, out_dir: Path) -> MethodResult:
        return load()(scene, pipe, seed, steps, out_dir)

    run.__qualname__ = run.__name__ = load.__name__.lstrip("_")
    return run


def _installed(package: str | None) -> bool:
    """Whether the third-party ``package`` a method needs can be imported."""
    return package is None or importlib.util.find_spec(package) is not None


def _fpro() -> MethodFn:
    from fpro.methods.fpro import fpro

    return fpro


def _fpro_n() -> MethodFn:
    from fpro.methods.fpro import fpro_n

    return fpro_n


def _fpro_r() -> MethodFn:
    from fpro.methods.fpro import fpro_r

    return fpro_r


def _sac() -> MethodFn:
    from fpro.methods.sb3 import sac

    return sac


def _td3() -> MethodFn:
    from fpro.methods.sb3 import td3

    return td3


def _ppg() -> MethodFn:
    from fpro.methods.ppg import ppg

    return ppg


def _slpr() -> MethodFn:
    from fpro.methods.cartesian.methods import run_slpr

    return run_slpr


def _m_slpr() -> MethodFn:
    from fpro.methods.cartesian.methods import run_m_slpr

    return run_m_slpr


def _search() -> MethodFn:
    from fpro.methods.search import run_search

    return run_search


#: (name in the paper's tables, the third-party package it needs, its loader).
_ENTRIES: tuple[tuple[str, str | None, Callable[[], MethodFn]], ...] = (
    ("fpro", "torch", _fpro),
    ("fpro-n", "torch", _fpro_n),
    ("fpro-r", "torch", _fpro_r),
    ("sac", "stable_baselines3", _sac),
    ("td3", "stable_baselines3", _td3),
    ("ppg", "torch", _ppg),
    ("slpr", "torch", _slpr),
    ("m-slpr", "torch", _m_slpr),
    ("search", None, _search),
)

#: Every registered method by its name in the paper's tables; a method whose package is
#: not installed is left out (``fpro bench`` reports it as not available).
METHODS: dict[str, MethodFn] = {
    name: _loaded(load) for name, package, load in _ENTRIES if _installed(package)
}


def get_method(name: str) -> MethodFn:
    """The registered method ``name``; a one-line ``FproError`` listing the known ones."""
    try:
        return METHODS[name]
    except KeyError:
        known = ", ".join(sorted(METHODS)) or "none"
        raise FproError(f"unknown method {name!r} (registered: {known})") from None
