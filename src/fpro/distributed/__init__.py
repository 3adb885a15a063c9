"""Ray, the engine that spreads bench runs and sweep trials over cores and machines.

Ray is an optional extra (``pip install 'fpro[dist]'``); nothing here imports it at module
level. ``ray_session`` joins the cluster at ``address`` or starts a local Ray with the CPUs
asked for, and shuts down only what it started. Each task states its CPUs (``num_cpus``)
and runs with the thread pools of torch, numba and BLAS sized to match
(``thread_env``, ``limit_threads``). docs/scale-out.md has the command lines.
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
from collections.abc import Iterator
from typing import Any

from fpro.errors import InputError

#: The environment variables that size a worker's thread pools at its start.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                    "NUMBA_NUM_THREADS")  # fmt: skip


def ray_installed() -> bool:
    return importlib.util.find_spec("ray") is not None


def require_ray(option: str, value: Any) -> Any:
    """The ``ray`` module, or a one-line InputError naming ``option`` and the extra."""
    if not ray_installed():
        raise InputError("needs Ray, which is not installed: pip install 'fpro[dist]'",
                         field=option, value=value)  # fmt: skip
    import ray

    return ray


def thread_env(cpus: int) -> dict[str, str]:
    """A task's ``runtime_env`` variables: every thread pool sized to its ``cpus``."""
    return {name: str(int(cpus)) for name in THREAD_VARIABLES}


def limit_threads(cpus: int) -> None:
    """Inside a task: torch, numba and BLAS threads to ``cpus`` (where each is loaded)."""
    import threadpoolctl

    threadpoolctl.threadpool_limits(int(cpus))
    if importlib.util.find_spec("torch") is not None:
        import torch

        torch.set_num_threads(int(cpus))
    import numba

    numba.set_num_threads(min(int(cpus), numba.config.NUMBA_NUM_THREADS))


@contextlib.contextmanager
def ray_session(address: str | None, num_cpus: int, cpus_per_task: int = 1,
                option: str = "--workers", value: Any = None) -> Iterator[Any]:
    """``ray`` connected to the cluster at ``address`` (``"auto"``: the one this machine
    belongs to), or to a local Ray of ``num_cpus`` CPUs started here and shut down after.
    The job's workers start with thread pools of ``cpus_per_task`` (set once for the job,
    so Ray reuses its workers; a per-task environment would start new ones). A Ray already
    initialised in this process is used as it is."""
    ray = require_ray(option, value)
    if ray.is_initialized():
        yield ray
        return
    kwargs: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False,
                              "include_dashboard": False,
                              "runtime_env": {"env_vars": thread_env(cpus_per_task)}}
    if address is None:
        kwargs["num_cpus"] = int(num_cpus)
    else:
        kwargs["address"] = address
    try:
        ray.init(**kwargs)
    except ConnectionError as exc:
        raise InputError(f"no Ray cluster there ({exc})", field="--ray-address",
                         value=address) from None  # fmt: skip
    try:
        yield ray
    finally:
        ray.shutdown()


def one_line(exc: BaseException) -> str:
    """A task's failure in one line: the original exception's type and first line."""
    cause = getattr(exc, "cause", None) or exc
    text = str(cause).strip().splitlines()
    return f"{type(cause).__name__}: {text[0] if text else ''}".rstrip(": ")
