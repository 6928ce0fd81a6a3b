"""The per-epoch log's columns (written to the run's ``metrics.csv`` through ``RunContext``),
optional TensorBoard, and the progress line."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from myomorph.progress import format_duration

LOG_NAME = "metrics.csv"
"""The log file of a run directory (``myomorph.rundir.store.METRICS``)."""

COLUMNS = (
    "step",
    "epoch",
    "time",
    "episodes",
    "train_return_mean",
    "train_return_std",
    "train_return_min",
    "train_return_max",
    "train_length_mean",
    "test_return_mean",
    "test_return_std",
    "test_length_mean",
    "test_final_distance_mean",
    "critic_loss",
    "q",
    "policy_loss",
    "kl_mean",
    "kl_std",
    "temperature",
    "alpha_mean",
    "alpha_std",
    "penalty_temperature",
    "std",
    "updates",
    "steps_per_second",
)
"""Columns of the log, in order. Train statistics cover the episodes that ended in the epoch;
test statistics the epoch's deterministic test episodes (``test_final_distance_mean``: the mean
hand-goal distance, m, at the end of the test episodes of tasks that report one, else empty). Losses and dual variables are means over
the epoch's gradient steps (empty before learning starts). ``time`` is wall seconds since the
run started, summed over resumed sessions; ``steps_per_second`` is the epoch's env steps over
its wall time (acting, env steps, updates and test episodes)."""

TIMING_COLUMNS = ("time", "steps_per_second")
"""Columns that depend on the machine's speed (everything else is reproducible)."""


def tensorboard_writer(run_dir: str | Path) -> Any:
    """A TensorBoard ``SummaryWriter`` in ``run_dir/tensorboard``, or None without tensorboard."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except Exception:  # noqa: BLE001 - tensorboard not installed: CSV only
        return None
    return SummaryWriter(str(Path(run_dir) / "tensorboard"))


def read_log(path: str | Path) -> list[dict[str, str]]:
    """Reads a run's ``metrics.csv`` as a list of dicts of strings."""
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def progress_line(row: dict[str, Any], total_steps: int, eta: float) -> str:
    """One line per epoch: steps, speed, returns and ETA."""

    def num(key: str) -> str:
        value = row.get(key)
        return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.1f}"

    return (
        f"epoch {row['epoch']} | steps {row['step']}/{total_steps} "
        f"| {row['steps_per_second']:.0f} steps/s | train {num('train_return_mean')} "
        f"| test {num('test_return_mean')} +- {num('test_return_std')} "
        f"| ETA {format_duration(eta)}"
    )
