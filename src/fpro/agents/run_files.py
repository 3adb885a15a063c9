"""Names of the files in a training run's folder, written by ``fpro.agents.trainer`` and
by the methods that train like it (``fpro.methods``)."""

from __future__ import annotations

CHECKPOINT_FILE = "checkpoint.pt"
POLICY_FILE = "policy.pt"
PROGRESS_FILE = "progress.csv"
METRICS_FILE = "metrics.json"
