"""Fig. 9: the squat under MPC with an unknown hip force, from a sweep's ``mpc_trajectory.npz`` files."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from .figure import default_out, new_figure
from .plots import colour_for


def plot_sweep(sweep_dir, out=None, by: str = "morphology", force_key: str = "hip_force") -> Path:
    """Hip (pelvis) height and cost over time of every MPC run of a sweep, one column per hip
    force (the ``force_key`` grid axis), lines per value of ``by`` (mean over seeds, thin: each
    seed), the force window shaded.

    Reads ``config.json`` and ``mpc_trajectory.npz`` of each run directory (``hip_height`` and
    ``cost_over_time``, written by the ``mpc`` learner); writes ``out`` (default
    ``SWEEP_DIR/report/squat_hip_force.png``).
    """
    sweep_dir = Path(sweep_dir)
    groups: dict[str, dict[str, list[tuple[np.ndarray, np.ndarray]]]] = defaultdict(lambda: defaultdict(list))
    windows: dict[str, tuple[float, float]] = {}
    dt = 0.01
    for run in sorted(p for p in sweep_dir.iterdir() if (p / "mpc_trajectory.npz").exists()):
        record = json.loads((run / "config.json").read_text())
        data = np.load(run / "mpc_trajectory.npz")
        if "hip_height" not in data:
            continue
        dt = float(data["dt"])
        force = record["config"].get(force_key, [0.0, 0.0, 0.0])
        key = "F = (" + ", ".join(f"{f:g}" for f in force) + ") N"
        windows[key] = tuple(record["config"].get("hip_force_window", (0.45, 0.5)))
        groups[key][str(record["cell"].get(by, record["config"].get(by, "run")))].append(
            (data["hip_height"], data["cost_over_time"])
        )
    if not groups:
        raise FileNotFoundError(f"no MPC run in {sweep_dir} has mpc_trajectory.npz with hip_height")
    columns = sorted(groups)
    fig = new_figure(figsize=(3.8 * len(columns), 5.6), layout="constrained")
    axes = fig.subplots(2, len(columns), squeeze=False)
    for c, key in enumerate(columns):
        labels = sorted(groups[key])
        for label in labels:
            colour = colour_for(label, labels)
            runs = groups[key][label]
            n = min(len(h) for h, _ in runs)
            heights = np.array([h[:n] for h, _ in runs])
            costs = np.array([k[: n - 1] for _, k in runs])
            t = dt * np.arange(n)
            for h in heights:
                axes[0, c].plot(t, h, color=colour, lw=0.5, alpha=0.4)
            axes[0, c].plot(t, heights.mean(0), color=colour, label=f"{label} (n={len(runs)})")
            axes[1, c].plot(t[1:], costs.mean(0), color=colour, label=label)
        for ax in axes[:, c]:
            ax.axvspan(*windows[key], color="0.85", zorder=0)
        axes[0, c].set(title=key, ylabel="hip height [m]")
        axes[1, c].set(xlabel="time [s]", ylabel="cost so far", yscale="log")
        axes[0, c].legend(fontsize=7)
    fig.suptitle(f"{sweep_dir.name}: squat under MPC, unknown hip force in the grey window")
    out = default_out(sweep_dir, out, "squat_hip_force.png")
    fig.savefig(out, dpi=110)
    return out
