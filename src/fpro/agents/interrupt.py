"""Stop a training run cleanly on SIGINT or SIGTERM.

The first signal only sets a flag: the update in flight finishes, the trainer writes a
checkpoint (the best policy is already on disk) and raises :class:`TrainingInterrupted`;
a second signal interrupts at once (the default behaviour). Handlers are installed only
in the main thread (Python allows no other) and restored afterwards.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

from fpro.errors import FproError

#: The exit code of a run stopped by a signal (128 + SIGINT).
INTERRUPTED_EXIT_CODE = 130


class TrainingInterrupted(FproError):
    """A training run stopped by a signal after checkpointing the last whole update."""

    def __init__(self, out_dir: Path, update: int, steps: int) -> None:
        self.out_dir, self.update, self.steps = out_dir, update, steps
        super().__init__(
            f"interrupted after update {update:,} ({steps:,} steps); checkpoint and best "
            f"policy are in {out_dir}. Resume with the same command and --resume "
            f"--out {out_dir}"
        )


class StopFlag:
    """Set by the first SIGINT/SIGTERM while :func:`stop_on_signals` is active."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def __bool__(self) -> bool:
        return self.signal is not None


@contextlib.contextmanager
def stop_on_signals() -> Iterator[StopFlag]:
    """A :class:`StopFlag` that the first SIGINT or SIGTERM sets (see the module doc)."""
    flag = StopFlag()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, frame: FrameType | None) -> None:
        if flag:  # a second signal: stop now
            for sig, old in previous.items():
                signal.signal(sig, old)
            raise KeyboardInterrupt
        flag.signal = signum

    for sig in previous:
        signal.signal(sig, handler)
    try:
        yield flag
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
