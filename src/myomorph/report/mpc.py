"""MPC cost-over-time figures (paper Fig. 7) from a sweep's ``mpc_trajectory.npz`` files."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from .figure import default_out, new_figure
from .labels import setting_text
from .plots import colour_for


def plot_sweep(sweep_dir, out=None, by: str = "morphology") -> Path:
    """Cost over time of every MPC run of a sweep: mean +- std over seeds per value of ``by``
    (lines), one panel per combination of the other grid axes; log scale, as the paper's Fig. 7.

    Reads ``config.json`` and ``mpc_trajectory.npz`` of each run directory (written by the
    ``mpc`` learner); writes ``out`` (default ``SWEEP_DIR/report/mpc_cost_over_time.png``).
    """
    sweep_dir = Path(sweep_dir)
    groups: dict[tuple, dict[str, list[np.ndarray]]] = defaultdict(lambda: defaultdict(list))
    dt = 0.01
    for run in sorted(p for p in sweep_dir.iterdir() if (p / "mpc_trajectory.npz").exists()):
        cell = json.loads((run / "config.json").read_text())["cell"]
        data = np.load(run / "mpc_trajectory.npz")
        dt = float(data["dt"])
        # list-valued axes (a hip force vector) become tuples, so a panel is a dict key
        panel = tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in cell.items() if k != by)
        groups[panel][str(cell.get(by, "run"))].append(data["cost_over_time"])
    if not groups:
        raise FileNotFoundError(f"no MPC run in {sweep_dir} has mpc_trajectory.npz")
    panels = sorted(groups)
    fig = new_figure(figsize=(4.2 * len(panels), 3.4), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        labels = sorted(groups[panel])
        for label in labels:
            arr = np.array(groups[panel][label])
            t = dt * np.arange(1, arr.shape[1] + 1)
            mean, std = arr.mean(axis=0), arr.std(axis=0)
            colour = colour_for(label, labels)
            ax.plot(t, mean, color=colour, label=f"{label} (n={len(arr)})")
            ax.fill_between(t, np.maximum(mean - std, 1e-12), mean + std, color=colour, alpha=0.2)
        ax.set(
            title=", ".join(setting_text(k, v) for k, v in panel) or "all",
            xlabel="time [s]",
            ylabel="cost so far",
            yscale="log",
        )
        ax.legend(fontsize=7)
    fig.suptitle(f"{sweep_dir.name}: MPC cost over time on the plant, mean +- std (ddof=0) over seeds")
    out = default_out(sweep_dir, out, "mpc_cost_over_time.png")
    fig.savefig(out, dpi=110)
    return out
