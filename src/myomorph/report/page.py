"""The Markdown page: summary tables of final values, figure links, failed and unfinished runs."""

from __future__ import annotations

import time

import numpy as np

from .load import SweepData
from .stats import BOOTSTRAP_REPS, BOOTSTRAP_SEED, iqm, mean_std, stratified_bootstrap_ci


def fmt(value: float) -> str:
    return f"{value:.6g}"


def summary_rows(sweep: SweepData, metric: str) -> list[dict]:
    """Per grid cell: counts and the final-value statistics over its finished seeds."""
    rows = []
    for cell in sweep.cells():
        finals = [v for v in (r.final(metric) for r in cell.done) if v is not None]
        row = {
            "cell": cell.cell,
            "n_done": len(cell.done),
            "n_failed": len(cell.failed),
            "n_incomplete": len(cell.incomplete),
            "n_values": len(finals),
            "values": finals,
        }
        if finals:
            values = np.array(finals)
            mean, std = mean_std(values)
            low, high = stratified_bootstrap_ci(values, iqm)
            row.update(mean=float(mean), std=float(std), iqm=float(iqm(values)), ci=(float(low), float(high)))
        rows.append(row)
    return rows


def _table(sweep: SweepData, metric: str) -> list[str]:
    head = [*sweep.axes, "n done", "n failed", "n incomplete", "mean", "std", "IQM [95% CI]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in summary_rows(sweep, metric):
        stats = (
            ["—"] * 3
            if "mean" not in row
            else [fmt(row["mean"]), fmt(row["std"]), f"{fmt(row['iqm'])} [{fmt(row['ci'][0])}, {fmt(row['ci'][1])}]"]
        )
        n_done = str(row["n_done"])
        if row["n_values"] != row["n_done"]:
            n_done += f" ({row['n_done'] - row['n_values']} without {metric})"
        cells = [str(row["cell"].get(a)) for a in sweep.axes]
        lines.append("| " + " | ".join([*cells, n_done, str(row["n_failed"]), str(row["n_incomplete"]), *stats]) + " |")
    return lines


def write_page(sweep: SweepData, metrics: list[str], figures: dict[str, list[str]], path, x: str) -> None:
    runs = sweep.runs
    count = {s: sum(r.status == s for r in runs) for s in ("done", "failed")}
    incomplete = [r for r in runs if r.status not in ("done", "failed")]
    out = [f"# {sweep.name}", ""]
    if sweep.description:
        out += [sweep.description, ""]
    out += [
        f"Learner `{sweep.learner}`; {len(runs)} runs: {count['done']} done, "
        f"{count['failed']} failed, {len(incomplete)} incomplete. Read from `{sweep.dir}` "
        f"on {time.strftime('%Y-%m-%d %H:%M:%S')}.",
        "",
        "Statistics over seeds, from finished runs only: mean ± population std (ddof=0); "
        "IQM = mean of the middle 50% of values (`scipy.stats.trim_mean(x, 0.25)`), with a "
        f"95% percentile bootstrap CI ({BOOTSTRAP_REPS} resamples of the seeds, "
        f"stratified per cell, RNG seed {BOOTSTRAP_SEED}). Final value: the `result.json` "
        "entry of that name where there is one, else the last metrics row.",
        "",
    ]
    damaged = [(r, r.metrics_problem) for r in runs]
    damaged = [(r, why) for r, why in damaged if why]
    if damaged:
        out += [
            "## Warning: metrics not contiguous",
            "",
            "These runs' `metrics.csv` lost rows; their curves are drawn on the rows that "
            "survive. Delete the run directory (or rerun an unfinished one) to recompute.",
            "",
            "| run | seed | problem |",
            "|---|---|---|",
        ]
        out += [f"| `{r.run_id}` | {r.seed} | {why} |" for r, why in damaged]
        out.append("")
    columns = sweep.numeric_columns()
    for metric in metrics:
        out += [f"## {metric}", ""]
        if metric not in columns and not any(metric in (r.result or {}) for r in runs):
            out += [
                f"**No run has a metric `{metric}`** (metrics columns: "
                f"{', '.join(f'`{c}`' for c in columns) or 'none'}).",
                "",
            ]
        out += [f"Final {metric} per cell:", "", *_table(sweep, metric), ""]
        for fig in figures.get(metric, []):
            out += [f"![{metric}: {fig}]({fig})", ""]
        out += [f"Curves: `{metric}` against `{x}`.", ""]
    failed = [r for r in runs if r.status == "failed"]
    if failed:
        out += ["## Failed runs", "", "| run | seed | error |", "|---|---|---|"]
        for r in failed:
            err = r.error or {}
            msg = f"{err.get('type', '?')}: {err.get('message', '')}".replace("|", "\\|")
            out.append(f"| `{r.run_id}` | {r.seed} | {msg.splitlines()[0] if msg else ''} |")
        out.append("")
    diverged = [r for r in runs if r.status == "done" and (r.result or {}).get("best_diverged")]
    if diverged:
        out += [
            "## Diverged runs",
            "",
            "Done, but even the best solution's simulation diverged: its cost is the "
            "divergence penalty and its final state is meaningless.",
            "",
            "| run | seed |",
            "|---|---|",
        ]
        out += [f"| `{r.run_id}` | {r.seed} |" for r in diverged]
        out.append("")
    if incomplete:
        out += ["## Incomplete runs", "", "| run | seed | status |", "|---|---|---|"]
        out += [f"| `{r.run_id}` | {r.seed} | {r.status} |" for r in incomplete]
        out.append("")
    if sweep.extra_dirs:
        out += [
            "## Not in the spec",
            "",
            "Run directories left out (not runs of the current spec): " + ", ".join(f"`{d}`" for d in sweep.extra_dirs),
            "",
        ]
    path.write_text("\n".join(out))
