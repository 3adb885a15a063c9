"""One BLAS thread inside the routing optimisers.

The fitter, the closure and the shortening solve many small dense least-squares steps
(SVDs of about 1000 x 120), where multithreaded OpenBLAS spends most of the time spinning
when the cores are shared (docs/benchmarks.md, "One BLAS thread in the optimisers"). One
thread also makes the results independent of the core count.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache, wraps
from typing import ParamSpec, TypeVar

from threadpoolctl import ThreadpoolController

P = ParamSpec("P")
R = TypeVar("R")


@cache
def _controller() -> ThreadpoolController:
    """The BLAS libraries loaded by numpy and scipy (inspected once)."""
    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS)

    return ThreadpoolController()


def single_threaded_blas(fn: Callable[P, R]) -> Callable[P, R]:
    """Run ``fn`` with every BLAS library limited to one thread."""

    @wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with _controller().limit(limits=1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper
