"""Reports of sweeps: learning-curve figures and a Markdown page, from run directories only.

``report(DIR)`` reads ``DIR/sweep.json`` and the run directories (never re-runs anything),
and writes to ``DIR/report/`` (or ``out``): per metric, ``<metric>_mean_std.png`` (mean ±
std over seeds, shaded) and ``<metric>_iqm.png`` (IQM with 95% stratified bootstrap CI), a
panel per combination of the panel axes and a coloured line per value of the line axis
(morphologies in the paper's colours); and ``report.md`` with the tables and links.

What is drawn comes from the spec's ``[report]`` table, else the learner's report defaults
(both recorded in ``sweep.json`` by the runner), else: the first numeric metrics column
that is not an x column or a wall time, against ``evaluations``/``generation``/``epoch``/
``steps``/``step`` (the first present) or the row number.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from .load import ROW, X_CANDIDATES, SweepData, load_sweep
from .plots import STATISTICS, colour_for, learning_curves
from .stats import iqm, mean_std, stratified_bootstrap_ci

__all__ = ["report", "load_sweep", "iqm", "mean_std", "stratified_bootstrap_ci", "colour_for"]


def _choose(sweep: SweepData) -> tuple[list[str], str, str | None, list[str], bool]:
    settings = sweep.report
    columns = sweep.numeric_columns()
    x = settings.get("x") or next((c for c in X_CANDIDATES if c in columns), ROW)
    metrics = list(settings.get("metrics") or [])
    if not metrics:
        metrics = [c for c in columns if c != x and c not in X_CANDIDATES and not re.search(r"wall|time", c)][:1]
    lines = settings.get("lines") or (
        "morphology" if "morphology" in sweep.axes else (sweep.axes[0] if sweep.axes else None)
    )
    panels = settings.get("panels")
    if panels is None:
        panels = [a for a in sweep.axes if a != lines]
    return metrics, x, lines, list(panels), bool(settings.get("logy", False))


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "metric"


def report(dir: Path, out: Path | None = None) -> Path:
    """Write figures and ``report.md`` for the sweep in ``dir``; return the page's path."""
    from .page import write_page

    sweep = load_sweep(Path(dir))
    for run in sweep.runs:
        why = run.metrics_problem
        if why:
            print(f"warning: {run.run_id}: metrics not contiguous: {why}", file=sys.stderr)
    out = Path(out) if out is not None else Path(dir) / "report"
    out.mkdir(parents=True, exist_ok=True)
    metrics, x, lines, panels, logy = _choose(sweep)
    figures: dict[str, list[str]] = {}
    for metric in metrics:
        for statistic in STATISTICS:
            name = f"{_slug(metric)}_{statistic}.png"
            learning_curves(sweep, metric, x, statistic, out / name, lines=lines, panels=panels, logy=logy)
            figures.setdefault(metric, []).append(name)
    page = out / "report.md"
    write_page(sweep, metrics, figures, page, x)
    return page
