"""Robustness of hopping to random forces (paper Fig. 10) from a sweep's ``forces.npz`` files.

``plot_sweep(SWEEP_DIR)`` (``myomorph forces SWEEP_DIR``) draws, per morphology:

* left: performance relative to the unperturbed mean against sigma_F: per run, the mean return
  of its episodes at sigma over its mean at sigma 0; the line is the mean over runs (seeds), the
  band their min..max, the dots the single runs;
* right: the COM height over time of the best run (highest unperturbed mean) for consecutive
  episodes at the trace's force level, with episode resets as dashed lines and pushes as ticks.

It also writes ``forces.md`` beside the PNG: the relative performance, mean episode length and
hops per episode per morphology and sigma. Reads saved files only.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from myomorph.studies.hopping import load, trace_of

from .figure import default_out, new_figure
from .plots import colour_for


def _runs(sweep_dir: Path, by: str) -> dict[str, list[tuple[Path, dict]]]:
    groups: dict[str, list[tuple[Path, dict]]] = {}
    for run in sorted(p for p in Path(sweep_dir).iterdir() if (p / "forces.npz").exists()):
        record = json.loads((run / "config.json").read_text())
        label = str(record["cell"].get(by, record["config"].get(by, run.name)))
        groups.setdefault(label, []).append((run, load(run / "forces.npz")))
    return groups


def relative_per_run(result: dict) -> np.ndarray:
    """(S,) mean return per sigma over the mean return at sigma 0 of one run."""
    sigmas = list(result["sigmas"])
    means = result["returns"].mean(axis=1)
    ref = means[sigmas.index(0.0)]
    return means / ref if ref != 0 else np.full(len(sigmas), np.nan)


def summary_table(groups: dict) -> str:
    """Markdown table: morphology, sigma, runs, relative mean (min..max), length, hops."""
    lines = [
        "| morphology | sigma [N m] | runs | relative return, mean (min..max) | episode length | hops/episode |",
        "|---|---|---|---|---|---|",
    ]
    for label, runs in groups.items():
        rel = np.array([relative_per_run(r) for _, r in runs])
        sigmas = runs[0][1]["sigmas"]
        for i, s in enumerate(sigmas):
            length = np.mean([r["lengths"][i].mean() for _, r in runs])
            hops = np.mean([r["hops"][i].mean() for _, r in runs])
            lines.append(
                f"| {label} | {s:g} | {len(runs)} | {rel[:, i].mean():.3f} ({rel[:, i].min():.3f}.."
                f"{rel[:, i].max():.3f}) | {length:.1f} | {hops:.2f} |"
            )
    return "\n".join(lines)


def plot_sweep(sweep_dir: Path, out: Path | None = None, by: str = "morphology") -> Path:
    """The Fig. 10 figure of a sweep of ``mpo-forces`` runs; returns the PNG path (default
    ``SWEEP_DIR/report/forces.png``; ``forces.md`` beside it)."""
    sweep_dir = Path(sweep_dir)
    groups = _runs(sweep_dir, by)
    if not groups:
        raise FileNotFoundError(f"no run in {sweep_dir} has forces.npz (use the 'mpo-forces' learner)")
    out = default_out(sweep_dir, out, "forces.png")
    labels = list(groups)
    fig = new_figure(figsize=(13, 3.2 + 2.4 * len(labels)), layout="constrained")
    grid = fig.add_gridspec(len(labels), 2, width_ratios=(1, 2))
    ax_rel = fig.add_subplot(grid[:, 0])
    for row, label in enumerate(labels):
        runs = groups[label]
        colour = colour_for(label, labels)
        sigmas = runs[0][1]["sigmas"]
        rel = np.array([relative_per_run(r) for _, r in runs])
        ax_rel.plot(sigmas, rel.mean(axis=0), "-", color=colour, lw=2, label=f"{label} ({len(runs)} runs)")
        ax_rel.fill_between(sigmas, rel.min(axis=0), rel.max(axis=0), color=colour, alpha=0.2, lw=0)
        for r in rel:
            ax_rel.plot(sigmas, r, ".", color=colour, ms=4)
        best = max(runs, key=lambda pr: pr[1]["returns"][list(pr[1]["sigmas"]).index(0.0)].mean())
        result = best[1]
        k = len(result["trace_sigmas"]) - 1
        trace = trace_of(result, k)
        t = np.arange(trace.com_height.size) * trace.dt
        ax = fig.add_subplot(grid[row, 1])
        ax.plot(t, trace.com_height, color=colour, lw=1.0)
        for start in trace.starts[1:]:
            ax.axvline(start * trace.dt, color="k", ls="--", lw=0.8)
        pushed = np.nonzero(trace.pushes)[0]
        if pushed.size:
            ax.plot(pushed * trace.dt, np.full(pushed.size, np.nanmin(trace.com_height)), "|", color="k", ms=6)
        ax.set(
            title=f"{label}, best run {best[0].name}: sigma {result['trace_sigmas'][k]:g} N m "
            "(dashed: reset, ticks: pushes)",
            xlabel="time [s] (episodes back to back)",
            ylabel="COM height [m]",
        )
    ax_rel.axhline(1.0, color="0.6", lw=0.8)
    ax_rel.set(
        xlabel="sigma_F [N m] (p = 0.05 per 0.01 s, hip, knee, ankle)",
        ylabel="return / unperturbed return",
        title="Random forces: relative performance",
    )
    ax_rel.legend(fontsize=8)
    fig.savefig(out, dpi=110)
    out.with_suffix(".md").write_text(summary_table(groups) + "\n")
    return out
