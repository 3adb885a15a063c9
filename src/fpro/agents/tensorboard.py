"""TensorBoard scalars of a training run (when the ``tensorboard`` package is installed)."""

from __future__ import annotations

import math
from pathlib import Path


class TensorBoardLog:
    """Scalars to ``out_dir/tb`` when the ``tensorboard`` package is importable, else nothing."""

    def __init__(self, log_dir: Path, purge_step: int | None) -> None:
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:
            self.writer = None
            return
        self.writer = SummaryWriter(str(log_dir), purge_step=purge_step)

    def log(self, row: dict[str, float]) -> None:
        if self.writer is None:
            return
        for key, value in row.items():
            if key not in ("update", "steps") and not math.isnan(value):
                self.writer.add_scalar(f"fpro/{key}", value, int(row["steps"]))

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
