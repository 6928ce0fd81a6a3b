"""``myomorph reproduce --plan``: what an output root still has to compute, and about how long.

A study ledger (``myomorph reproduce --budget medium --out DIR``) is computed over many working
sessions. Before starting one, a user wants to know what is left: per spec, how many runs are
done, would be adopted from another sweep (:mod:`myomorph.experiments.reuse`), are being
computed, are interrupted or failed, or are not started; and the compute time the rest needs.

The compute time of a finished run is what its ``events.jsonl`` records: the ``wall_s`` of its
``done`` and ``failed`` attempts, and for an ``interrupted`` one the time since its ``start`` or
``resume`` (work before the last ``restart`` is not counted; an attempt killed without an event
is not counted). A run still to compute is estimated by the median compute time of the finished
runs most like it (:func:`estimate_seconds`); an interrupted or running one by that estimate less
what it has spent. A trainer's run (a config with ``steps``) of a task no finished run has is
estimated *by analogy*: from the finished runs that train the same way (the same training
learner, agent preset and agent settings) on other tasks, their seconds per env step times its
steps. Under the released code's schedule the updates are most of a run's time and they do not
depend on the task, but the env's own cost does: the plan counts such runs separately. The
figures are the wall times of the machine the runs ran on, with whatever ran beside them: an
estimate, not a promise. Nothing is computed or written.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from pathlib import Path

from myomorph.progress import format_duration
from myomorph.rundir import store

from .learners import LearnerError, get_learner
from .reuse import find_source, finished_records, finished_runs, run_key, training_key
from .runner import RunStatus, sweep_statuses
from .spec import RunSpec, canonical_json, check_budget, load_spec

#: The columns of the plan, in order: a run's state as the plan counts it.
STATES = ("done", "adopt", "running", "partial", "failed", "pending")


def compute_seconds(run_dir: Path) -> float:
    """The compute time a run directory's events record (module docstring), in seconds."""
    total, opened = 0.0, {}
    for event in store.read_events(Path(run_dir)):
        kind = event.get("event")
        if kind == "restart":  # what came before was discarded
            total, opened = 0.0, {}
        elif kind in ("start", "resume"):
            opened[event.get("invocation")] = float(event.get("time", 0.0))
        elif kind in ("done", "failed") and isinstance(event.get("wall_s"), (int, float)):
            total += float(event["wall_s"])
            opened.pop(event.get("invocation"), None)
        elif kind == "interrupted" and event.get("invocation") in opened:
            total += max(float(event.get("time", 0.0)) - opened.pop(event["invocation"]), 0.0)
    return total


@dataclass(frozen=True)
class _Finished:
    learner: str
    task: object
    cell: str  # the config without the seed
    seconds: float
    schedule: str | None  # how it trains (for estimates by analogy), None for non-trainers
    steps: float | None


def _finished(root: Path) -> dict[str, list[_Finished]]:
    """Sweep directory name -> its finished runs with their compute times."""
    out: dict[str, list[_Finished]] = {}
    for run_dir, record in finished_records(root):
        seconds = compute_seconds(run_dir)
        if seconds <= 0:
            continue
        config = record["config"]
        out.setdefault(run_dir.parent.name, []).append(
            _Finished(
                str(record.get("learner")),
                config.get("task"),
                canonical_json(config),
                seconds,
                _schedule(str(record.get("learner")), config),
                _steps(config),
            )
        )
    return out


def _steps(config: dict) -> float | None:
    steps = config.get("steps")
    return float(steps) if isinstance(steps, (int, float)) and not isinstance(steps, bool) and steps > 0 else None


def _schedule(learner: str, config: dict) -> str | None:
    """How a trainer's run trains (its training learner, agent preset and agent settings), or
    None for a run without ``steps``."""
    if _steps(config) is None:
        return None
    try:
        trainer = getattr(get_learner(learner), "trains_as", None) or learner
    except LearnerError:
        return None
    return canonical_json({"learner": trainer, "preset": config.get("agent_preset"), "agent": config.get("agent")})


def estimate_seconds(run: RunSpec, sweep: str, finished: dict[str, list[_Finished]]) -> float | None:
    """The compute time run ``run`` of sweep ``sweep`` will take: the median over the finished
    runs of the same cell in that sweep (other seeds), else of that sweep, else of the same
    learner and task anywhere in the root; None when there are none (see
    :func:`estimate_by_analogy`)."""
    cell = canonical_json(run.config)
    own = finished.get(sweep, [])
    anywhere = [f for runs in finished.values() for f in runs]
    for pool in (
        [f for f in own if f.cell == cell],
        own,
        [f for f in anywhere if f.learner == run.learner and f.task == run.config.get("task")],
    ):
        if pool:
            return statistics.median(f.seconds for f in pool)
    return None


def estimate_by_analogy(run: RunSpec, finished: dict[str, list[_Finished]]) -> float | None:
    """For a trainer's run: the median seconds per env step of the finished runs that train the
    same way (:func:`_schedule`) on any task, times the run's steps; None without such runs."""
    schedule, steps = _schedule(run.learner, run.config), _steps(run.config)
    if schedule is None or steps is None:
        return None
    rates = [f.seconds / f.steps for runs in finished.values() for f in runs if f.schedule == schedule and f.steps]
    return statistics.median(rates) * steps if rates else None


@dataclass
class SpecPlan:
    """One spec's sweep: run counts by state (:data:`STATES`) and the compute time left."""

    spec: str
    sweep: str
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATES, 0))
    seconds_left: float = 0.0
    unknown: int = 0  # runs left without an estimate
    by_analogy: int = 0  # runs left estimated from other tasks' runs (estimate_by_analogy)

    @property
    def runs(self) -> int:
        return sum(self.counts.values())


def _state(st: RunStatus, record: dict, sources, planned: set) -> str:
    """The plan's state of a run: ``adopt`` when a finished run of another sweep is the same
    computation (or training), or when one planned before it is (it is adopted once that one
    has finished; :func:`plan` lists specs in the order ``reproduce`` runs them)."""
    if st.status == "done":
        return st.status
    if st.status != "running" and find_source(record, sources) is not None:
        return "adopt"  # the same run (done), or the same training (then only the evaluation)
    key = training_key(record["learner"], record["seed"], record["config"]) or run_key(
        record["learner"], record["seed"], record["config"]
    )
    if key is not None and key in planned and st.status != "running":
        return "adopt"
    if key is not None:
        planned.add(key)
    return st.status


def plan(out: str | Path, budget: str, specs: list[str]) -> list[SpecPlan]:
    """Each spec's :class:`SpecPlan` in output root ``out`` at ``budget`` (computes nothing).

    A run that an earlier run of the plan computes too (the same run or training, e.g. Fig. 4's
    muscle and torque runs are Fig. 3's) counts as ``adopt``, not twice; give ``specs`` in the
    order they will run."""
    check_budget(budget)
    out = Path(out)
    finished = _finished(out)
    every_source = finished_runs(out)  # read once; each spec adopts from the other sweeps only
    planned: set = set()  # the trainings (or runs) counted as computed by an earlier run
    plans = []
    for name in specs:
        spec = load_spec(name)
        runs = spec.expand(budget=budget)
        sweep_dir = out / spec.sweep_name(budget=budget)
        sources = [s for s in every_source if s.dir.parent.name != sweep_dir.name]
        row = SpecPlan(name, sweep_dir.name)
        for run, st in zip(runs, sweep_statuses(runs, sweep_dir), strict=True):
            state = _state(st, run.record(), sources, planned)
            row.counts[state] += 1
            if state in ("done", "adopt"):
                continue
            estimate = estimate_seconds(run, sweep_dir.name, finished)
            if estimate is None:
                estimate = estimate_by_analogy(run, finished)
                if estimate is None:
                    row.unknown += 1
                    continue
                row.by_analogy += 1
            spent = compute_seconds(st.dir) if st.dir.exists() else 0.0
            row.seconds_left += max(estimate - spent, 0.0)
        plans.append(row)
    return plans


def format_plan(plans: list[SpecPlan], out: str | Path, budget: str, workers: int = 1) -> str:
    """The plan as a table with a total: the compute time left, and on ``workers`` cores."""
    width = max([len(p.spec) for p in plans] + [4])
    head = f"{'spec':<{width}} {'runs':>5} " + " ".join(f"{s:>7}" for s in STATES) + "   left (h:mm:ss)"
    lines = [f"{budget} budget in {out}: what is left to compute (estimated from finished runs)", head]
    for p in plans:
        left = format_duration(p.seconds_left) + (f" + {p.unknown} unknown" if p.unknown else "")
        left += f" ({p.by_analogy} by analogy)" if p.by_analogy else ""
        cells = " ".join(f"{p.counts[s]:>7}" for s in STATES)
        lines.append(f"{p.spec:<{width}} {p.runs:>5} {cells}   {left}")
    todo = sum(p.counts[s] for p in plans for s in ("running", "partial", "failed", "pending"))
    seconds = sum(p.seconds_left for p in plans)
    unknown = sum(p.unknown for p in plans)
    adopt = sum(p.counts["adopt"] for p in plans)
    bound = "at least " if unknown else ""
    total = (
        f"total: {todo} runs to compute ({adopt} more adopted), {bound}{format_duration(seconds)} of compute"
        f"; on {workers} worker{'s' if workers != 1 else ''} {bound or 'about '}"
        f"{format_duration(seconds / max(workers, 1))}"
    )
    analogy = sum(p.by_analogy for p in plans)
    if analogy:
        total += (
            f"; {analogy} runs estimated by analogy (other tasks' runs of the same training schedule, "
            "per env step: the env's own cost differs)"
        )
    if unknown:
        total += f"; {unknown} runs without an estimate (no finished run like them yet)"
    lines.append(total)
    return "\n".join(lines)


__all__ = ["STATES", "SpecPlan", "compute_seconds", "estimate_by_analogy", "estimate_seconds", "format_plan", "plan"]
