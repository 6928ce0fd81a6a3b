"""Learning-curve figures (matplotlib, Agg canvas; pyplot's global state is not touched)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from .labels import distinct_texts, setting_text
from .load import ROW, Cell, RunData, SweepData
from .stats import iqm, mean_std, stratified_bootstrap_ci

#: The paper's colours (its \definecolor{red}{HTML}{d62728} etc.).
PAPER_COLOURS = {
    "muscle": "#d62728",  # red
    "torque": "#4e79a7",  # blue
    "pd": "#e28bf3",  # pink
    "lowpass-slow": "#b07aa1",  # purple
    "lowpass-fast": "#59a14f",  # green
}
FALLBACK_COLOURS = (
    "#f28e2b",
    "#76b7b2",
    "#edc948",
    "#9c755f",
    "#bab0ac",
    "#17becf",
    "#8c564b",
    "#7f7f7f",
    "#bcbd22",
    "#1f77b4",
)
MAX_POINTS = 300

STATISTICS = {
    "mean_std": "mean ± std (ddof=0)",
    "iqm": "IQM, 95% stratified bootstrap CI",
}


def colour_for(value, values: list) -> str:
    """The paper's colour for a morphology name (exact, or by prefix such as ``torque60``),
    else a fallback colour fixed by the value's position among ``values``."""
    key = str(value).lower().replace("_", "-")
    if key in PAPER_COLOURS:
        return PAPER_COLOURS[key]
    for name, colour in PAPER_COLOURS.items():
        if key.startswith(name):
            return colour
    others = [v for v in values if str(v).lower().replace("_", "-") not in PAPER_COLOURS]
    i = others.index(value) if value in others else len(others)
    return FALLBACK_COLOURS[i % len(FALLBACK_COLOURS)]


def curve_matrix(runs: list[RunData], metric: str, x: str) -> tuple[np.ndarray, np.ndarray] | None:
    """``(x, Y)`` with one row of ``Y`` per run that has the metric, on a common x grid.

    Runs with identical x columns are stacked as they are; otherwise every run is linearly
    interpolated onto the shortest run's x inside the range all runs cover. At most
    ``MAX_POINTS`` evenly spaced points are kept (the last one always).
    """
    pairs = [(r.column(x), r.column(metric)) for r in runs]
    pairs = [(xs, ys) for xs, ys in pairs if xs is not None and ys is not None and len(ys)]
    if not pairs:
        return None
    if all(len(xs) == len(pairs[0][0]) and np.array_equal(xs, pairs[0][0]) for xs, _ in pairs):
        grid, ys = pairs[0][0], np.stack([y for _, y in pairs])
    else:
        lo = max(np.nanmin(xs) for xs, _ in pairs)
        hi = min(np.nanmax(xs) for xs, _ in pairs)
        shortest = min((xs for xs, _ in pairs), key=len)
        grid = shortest[(shortest >= lo) & (shortest <= hi)]
        if not len(grid):
            return None
        ys = np.stack([np.interp(grid, xs, y) for xs, y in pairs])
    if len(grid) > MAX_POINTS:
        keep = np.unique(np.linspace(0, len(grid) - 1, MAX_POINTS).round().astype(int))
        grid, ys = grid[keep], ys[:, keep]
    return grid, ys


def _band(ys: np.ndarray, statistic: str):
    if statistic == "mean_std":
        mean, std = mean_std(ys, axis=0)
        return mean, mean - std, mean + std
    low, high = stratified_bootstrap_ci(ys, iqm)
    return iqm(ys, axis=0), low, high


def _seed_counts(counts: list[int]) -> str:
    counts = sorted(set(counts))
    if not counts:
        return "0 seeds"
    if len(counts) == 1:
        return f"{counts[0]} seed{'s' if counts[0] != 1 else ''}"
    return f"{counts[0]}–{counts[-1]} seeds"


def learning_curves(
    sweep: SweepData,
    metric: str,
    x: str,
    statistic: str,
    path: Path,
    *,
    lines: str | None,
    panels: list[str],
    logy: bool = False,
) -> Path:
    """One figure: a panel per combination of ``panels`` axes, a line per ``lines`` value."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cells = sweep.cells()
    panel_keys = list(itertools.product(*(sweep.axis_values(a) for a in panels)))
    line_values = sweep.axis_values(lines) if lines else [None]
    ncols = min(len(panel_keys), 3)
    nrows = math.ceil(len(panel_keys) / ncols)
    fig = Figure(figsize=(max(4.4 * ncols, 6.0), 3.4 * nrows + 0.9), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True).ravel()
    # Panels share their y axis, except across values of the first of several panel axes (a
    # task per row: a squat's cost and a jump's height have different scales).
    first_of_group: dict = {}
    for ax, key in zip(axes, panel_keys):
        group = key[0] if len(panels) > 1 else None
        if group in first_of_group:
            ax.sharey(first_of_group[group])
        else:
            first_of_group[group] = ax
    n_done, bands, positive = [], [], []
    for ax, key in zip(axes, panel_keys):
        where = dict(zip(panels, key))
        for value, text in zip(line_values, distinct_texts(line_values)):
            match = [
                c
                for c in cells
                if all(c.cell.get(a) == v for a, v in where.items()) and (lines is None or c.cell.get(lines) == value)
            ]
            if not match:
                continue
            cell: Cell = match[0]
            curves = curve_matrix(cell.done, metric, x)
            notes = [f"n={len(curves[1]) if curves else 0}"]
            notes += [f"{len(cell.failed)} failed"] if cell.failed else []
            notes += [f"{len(cell.incomplete)} unfinished"] if cell.incomplete else []
            name = "all" if lines is None else (value if isinstance(value, str) else f"{lines}={text}")
            label = f"{name} ({', '.join(notes)})"
            colour = colour_for(value, line_values)
            if curves is None:
                ax.plot([], [], color=colour, label=label)
                continue
            grid, ys = curves
            n_done.append(len(ys))
            centre, low, high = _band(ys, statistic)
            positive.append(ys[np.isfinite(ys)])
            ax.plot(grid, centre, color=colour, lw=1.6, label=label)
            bands.append((ax, grid, low, high, colour))
        ax.set_title(", ".join(setting_text(a, v) for a, v in where.items()), fontsize=10)
        ax.set_xlabel("row" if x == ROW else x)
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes[len(panel_keys) :]:
        ax.set_visible(False)
    values = np.concatenate(positive) if positive else np.array([])
    logy = logy and len(values) > 0 and bool(np.all(values > 0))
    floor = values.min() / 2 if logy else None
    for ax, grid, low, high, colour in bands:
        if logy:  # a band reaching zero or below runs off the bottom of a log axis
            low = np.where(low > floor, low, floor / 10)
        ax.fill_between(grid, low, high, color=colour, alpha=0.2, lw=0)
    if logy:
        for ax in axes[: len(panel_keys)]:
            ax.set_yscale("log")
            ax.set_ylim(bottom=floor)
    fig.suptitle(
        f"{sweep.name}: {metric}\n{STATISTICS[statistic]} over {_seed_counts(n_done)} (n per line in legend)",
        fontsize=11,
    )
    fig.savefig(path, dpi=110)
    return path
