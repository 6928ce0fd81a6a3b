"""Robustness trajectory figures (paper Fig. 8) from a sweep's ``robustness.npz`` files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from myomorph.rl.robustness import Rollouts, load

from .figure import default_out, new_figure
from .plots import FALLBACK_COLOURS


def plot_trajectories(by_label: dict[str, list[Rollouts]], out: Path, goals_shown: int = 3) -> Path:
    """Hand paths and joint angles: one row per label (e.g. morphology), one column pair per load.

    Args:
        by_label: label -> the conditions of that policy (the first is the unperturbed one).
        out: the PNG path.
        goals_shown: how many goals to draw (the paper shows three), one colour each.
    """
    labels = list(by_label)
    loads = [r.name for r in by_label[labels[0]][1:]] or ["none"]
    fig = new_figure(figsize=(5 * len(loads) * 2, 3.6 * len(labels)), layout="constrained")
    axes = fig.subplots(len(labels), 2 * len(loads), squeeze=False)
    for row, label in enumerate(labels):
        base, perturbed = by_label[label][0], by_label[label][1:] or [by_label[label][0]]
        for col, cond in enumerate(perturbed):
            ax_xy, ax_q = axes[row, 2 * col], axes[row, 2 * col + 1]
            for g in range(min(goals_shown, len(cond.goals))):
                c = FALLBACK_COLOURS[g % len(FALLBACK_COLOURS)]
                ax_xy.plot(base.hand[g, :, 1], -base.hand[g, :, 0], ls="--", color=c, lw=0.8)
                ax_xy.plot(cond.hand[g, :, 1], -cond.hand[g, :, 0], color=c, lw=1.2)
                ax_xy.plot(cond.goals[g, 1], -cond.goals[g, 0], "o", mfc="none", color=c, ms=9)
                t = np.arange(cond.joints.shape[1]) * cond.dt
                for j, ls in zip(range(cond.joints.shape[2]), ("-", ":")):
                    ax_q.plot(t, cond.joints[g, :, j], ls=ls, color=c, lw=1.0)
                    ax_q.plot(t, base.joints[g, :, j], ls="--", color=c, lw=0.5, alpha=0.6)
            ax_xy.set(
                title=f"{label}: hand paths, {cond.name} (dashed: no load)",
                xlabel="y [m]",
                ylabel="height -x [m]",
                aspect="equal",
            )
            ax_q.set(title=f"{label}: joints (solid shoulder, dotted elbow)", xlabel="time [s]", ylabel="angle [rad]")
    fig.suptitle(f"Fixed-goal reaching under loads never seen in training ({goals_shown} goals shown)")
    fig.savefig(out, dpi=110)
    return out


def plot_sweep(sweep_dir: Path, out: Path | None = None, by: str = "morphology", goals: int = 3) -> Path:
    """The figure for a sweep of ``mpo`` runs with robustness evaluations: per value of ``by``
    (a grid axis), the run with the best final test return, as the paper shows.

    Reads each finished run directory's ``config.json``, ``result.json`` and ``robustness.npz``; writes
    ``out`` (default ``SWEEP_DIR/report/robustness.png``); ``goals``: how many of the fixed
    goals to draw (the paper shows three; up to the run's ``robustness_goals``).
    """
    if not (isinstance(goals, int) and goals >= 1):
        raise ValueError(f"robustness: goals must be a positive integer, got {goals!r}")
    sweep_dir = Path(sweep_dir)
    best: dict[str, tuple[float, Path]] = {}
    finished = (p for p in sweep_dir.iterdir() if (p / "robustness.npz").exists() and (p / "result.json").exists())
    for run in sorted(finished):
        record = json.loads((run / "config.json").read_text())
        result = json.loads((run / "result.json").read_text())
        label = str(record["cell"].get(by, record["config"].get("env_id")))
        score = result.get("test_return_mean") or float("-inf")
        if label not in best or score > best[label][0]:
            best[label] = (score, run)
    if not best:
        raise FileNotFoundError(f"no run in {sweep_dir} has robustness.npz (set 'robustness' in the spec)")
    out = default_out(sweep_dir, out, "robustness.png")
    return plot_trajectories(
        {label: load(run / "robustness.npz") for label, (_, run) in best.items()}, out, goals_shown=goals
    )
