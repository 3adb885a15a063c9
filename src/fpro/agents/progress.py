"""A rich progress bar for training: steps/s, mean return, best l_align, stage reached."""

from __future__ import annotations

import math
from types import TracebackType

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn


def _fmt(value: float, spec: str) -> str:
    return "-" if math.isnan(value) else format(value, spec)


class TrainProgress:
    """Context manager and training callback: ``with TrainProgress(total, done) as bar``.

    The bar appears with the first update, so an error in the set-up prints no bar.
    """

    def __init__(self, total_steps: int, done_steps: int = 0, enabled: bool = True) -> None:
        self._progress = Progress(
            TextColumn("[bold]train"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[stats]}"),
            TimeRemainingColumn(),
            disable=not enabled,
        )
        self._task = self._progress.add_task(
            "train", total=total_steps, completed=done_steps, stats=""
        )
        self._started = False

    def __enter__(self) -> TrainProgress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._started:
            self._progress.stop()

    def __call__(self, row: dict[str, float]) -> None:
        stats = (
            f"{_fmt(row['steps_per_s'], ',.0f')} steps/s  return {_fmt(row['mean_return'], '.2f')}"
            f"  best l_align {_fmt(row['best_l_align'], '.3f')}"
            f"  stage {_fmt(row['max_stage'], '.0f')}"
        )
        if not self._started:
            self._progress.start()
            self._started = True
        self._progress.update(self._task, completed=int(row["steps"]), stats=stats)
