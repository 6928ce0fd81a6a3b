"""COM-height traces of hopping policies, from ``<run>_trace.npz`` files saved by
``python -m myomorph.studies.hopping`` (``myomorph hop-traces FILES... --out trace.png``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from myomorph.studies.hopping import load_trace

from .figure import new_figure
from .plots import colour_for


def plot_traces(paths: list[str | Path], out: str | Path) -> Path:
    """One row per trace file: COM height over consecutive episodes (dashed lines: resets, with
    each episode's hop count; ticks: random pushes, if any); returns ``out``."""
    loaded = [load_trace(p) for p in paths]
    if not loaded:
        raise ValueError("hop-traces: no trace files given")
    labels = [
        str(meta.get("env", meta.get("run", i))).split("-")[-2] if "env" in meta else str(i)
        for i, (_, meta) in enumerate(loaded)
    ]
    fig = new_figure(figsize=(12, 2.6 * len(loaded)), layout="constrained")
    axes = fig.subplots(len(loaded), 1, squeeze=False)[:, 0]
    for ax, (trace, meta), label in zip(axes, loaded, labels):
        t = np.arange(trace.com_height.size) * trace.dt
        ax.plot(t, trace.com_height, color=colour_for(label, labels), lw=1.0)
        hops = str(meta.get("hops", "")).split()
        for i, start in enumerate(trace.starts):
            if i:
                ax.axvline(start * trace.dt, color="k", ls="--", lw=0.8)
            if i < len(hops):
                ax.text(
                    start * trace.dt, 1.0, f" {hops[i]} hops", transform=ax.get_xaxis_transform(), va="top", fontsize=8
                )
        pushed = np.nonzero(trace.pushes)[0]
        if pushed.size:
            ax.plot(pushed * trace.dt, np.full(pushed.size, trace.com_height.min()), "|", color="k", ms=6)
        ax.set(
            title=f"{meta.get('run', '')} ({meta.get('env', '')}, sigma {meta.get('sigma', 0):g}): "
            f"returns {' '.join(f'{r:.0f}' for r in trace.returns)}",
            xlabel="time [s] (episodes back to back; dashed: reset)",
            ylabel="COM height [m]",
        )
    fig.savefig(out, dpi=110)
    return Path(out)
