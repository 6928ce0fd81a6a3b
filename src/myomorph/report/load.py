"""Read a sweep directory (run directories only; nothing is recomputed) and group its runs."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from myomorph.rundir import store

X_CANDIDATES = ("evaluations", "generation", "epoch", "steps", "step")
ROW = "row"  # x = the metrics row number (1, 2, ...)


@dataclass
class RunData:
    run_id: str
    dir: Path
    seed: int
    cell: dict
    status: str
    result: dict | None = None
    error: dict | None = None
    _metrics: dict | None = field(default=None, repr=False)

    @property
    def metrics(self) -> dict[str, np.ndarray]:
        """Numeric columns of metrics.csv (empty cells are NaN); {} when there is none."""
        if self._metrics is None:
            self._metrics = read_metrics(self.dir / store.METRICS)
        return self._metrics

    @property
    def metrics_problem(self) -> str | None:
        """Why this run's ``metrics.csv`` is not a contiguous series of rows, or None."""
        return metrics_problem(self.dir)

    def column(self, name: str) -> np.ndarray | None:
        if name == ROW:
            n = len(next(iter(self.metrics.values()), []))
            return np.arange(1, n + 1, dtype=float)
        return self.metrics.get(name)

    def final(self, metric: str) -> float | None:
        """``result.json[metric]`` if it is a number, else the last finite metrics value."""
        value = (self.result or {}).get(metric)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        col = self.metrics.get(metric)
        if col is None or not np.isfinite(col).any():
            return None
        return float(col[np.isfinite(col)][-1])


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        return {}
    if not rows:
        return {}
    header, body = rows[0], [r for r in rows[1:] if len(r) == len(rows[0])]
    out = {}
    for j, name in enumerate(header):
        try:
            out[name] = np.array([float(r[j]) if r[j] != "" else math.nan for r in body])
        except ValueError:  # a text column
            continue
    return out


INDEX_COLUMNS = ("generation", "epoch")
"""Columns that count rows 1, 2, ...: a gap in them means rows are missing."""


def metrics_problem(run_dir: Path) -> str | None:
    """Why a run's ``metrics.csv`` is not contiguous (torn rows, a gap in its generation or
    epoch count, fewer rows than the finished run wrote), or None when it is."""
    path = Path(run_dir) / store.METRICS
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        rows = []
    problems = []
    if rows:
        torn = sum(len(r) != len(rows[0]) for r in rows[1:])
        if torn:
            problems.append(f"{torn} torn rows")
        for name in INDEX_COLUMNS:
            if name in rows[0]:
                j = rows[0].index(name)
                try:
                    values = [int(float(r[j])) for r in rows[1:] if len(r) == len(rows[0])]
                except ValueError:
                    break
                for a, b in zip([0, *values], values):
                    if b != a + 1:
                        problems.append(f"{name} jumps from {a} to {b} (rows missing)")
                        break
                break
    done = [e for e in store.read_events(run_dir) if e.get("event") == "done"]
    expected = done[-1].get("metrics_rows") if done else None
    found = max(len(rows) - 1, 0)
    if expected is not None and found < expected:
        problems.append(f"{found} of the {expected} rows the run wrote (rows missing)")
    return "; ".join(problems) or None


@dataclass
class Cell:
    """The runs of one grid cell (all seeds)."""

    cell: dict
    runs: list[RunData]

    def with_status(self, *statuses: str) -> list[RunData]:
        return [r for r in self.runs if r.status in statuses]

    @property
    def done(self) -> list[RunData]:
        return self.with_status("done")

    @property
    def failed(self) -> list[RunData]:
        return self.with_status("failed")

    @property
    def incomplete(self) -> list[RunData]:
        return self.with_status("running", "partial", "pending")


@dataclass
class SweepData:
    dir: Path
    name: str
    description: str
    learner: str
    axes: list[str]
    report: dict
    runs: list[RunData]
    extra_dirs: list[str]  # run directories not in the sweep's spec (left out of the report)

    def cells(self) -> list[Cell]:
        groups: dict[str, Cell] = {}
        for run in self.runs:
            key = repr([run.cell.get(a) for a in self.axes])
            groups.setdefault(key, Cell(dict(run.cell), [])).runs.append(run)
        return list(groups.values())

    def axis_values(self, axis: str) -> list:
        values = []
        for run in self.runs:
            if run.cell.get(axis) not in values:
                values.append(run.cell.get(axis))
        return values

    def numeric_columns(self) -> list[str]:
        cols: list[str] = []
        for run in self.runs:
            for c in run.metrics:
                if c not in cols:
                    cols.append(c)
        return cols


def _run_data(run_dir: Path, run_id: str, seed: int, cell: dict) -> RunData:
    status = store.run_status(run_dir)
    error = None
    if status == "failed":
        try:
            error = store.read_json(run_dir / store.ERROR)
        except store.CorruptFile as exc:
            error = {"type": "CorruptFile", "message": str(exc)}
    return RunData(
        run_id,
        run_dir,
        seed,
        cell,
        status,
        result=store.read_json(run_dir / store.RESULT) if status == "done" else None,
        error=error,
    )


def load_sweep(sweep_dir: Path) -> SweepData:
    """The runs of a sweep directory. With ``sweep.json`` the spec's runs are read (missing
    ones count as pending, stray directories are listed); without, every run directory. A
    single run's directory (it holds ``config.json``) reads as a sweep of that one run."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise FileNotFoundError(f"no sweep directory {sweep_dir}")
    if (sweep_dir / store.CONFIG).is_file():  # one run's directory (e.g. ``myomorph train``)
        rec = store.read_json(sweep_dir / store.CONFIG)
        run = _run_data(sweep_dir, rec.get("run_id", sweep_dir.name), rec["seed"], rec.get("cell", {}))
        return SweepData(
            sweep_dir, sweep_dir.name, "", rec.get("learner", "?"), [], dict(rec.get("report", {})), [run], []
        )
    on_disk = sorted(p.name for p in sweep_dir.iterdir() if (p / store.CONFIG).is_file())
    sweep = store.read_json(sweep_dir / "sweep.json")
    runs = []
    if sweep is not None:
        for entry in sweep["runs"]:
            runs.append(_run_data(sweep_dir / entry["run_id"], entry["run_id"], entry["seed"], entry["cell"]))
        listed = {entry["run_id"] for entry in sweep["runs"]}
        extra = [d for d in on_disk if d not in listed]
        axes, meta = list(sweep.get("axes", [])), sweep
    else:
        for name in on_disk:
            rec = store.read_json(sweep_dir / name / store.CONFIG)
            runs.append(_run_data(sweep_dir / name, name, rec["seed"], rec.get("cell", {})))
        extra, axes = [], []
        for run in runs:
            axes += [a for a in run.cell if a not in axes]
        meta = {"learner": store.read_json(sweep_dir / on_disk[0] / store.CONFIG)["learner"]} if runs else {}
    if not runs:
        raise FileNotFoundError(f"no runs in {sweep_dir} (give a sweep directory OUT/<name>)")
    return SweepData(
        sweep_dir,
        meta.get("name", sweep_dir.name),
        meta.get("description", ""),
        meta.get("learner", "?"),
        axes,
        dict(meta.get("report", {})),
        runs,
        extra,
    )
