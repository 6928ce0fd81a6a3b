"""The resumable sweep runner.

``run_spec`` expands a spec into runs and computes the ones not finished yet:

- a run with ``result.json`` is finished and skipped;
- a run locked by a live process (another runner) is left alone and reported ``running``;
- an interrupted run (killed, crashed, Ctrl-C) resumes from its checkpoint;
- a failed run (``error.json``) is retried on the next invocation, resuming from its
  checkpoint if it has one, unless ``retry_failed=False`` (CLI ``--skip-failed``); delete a
  run's directory to recompute it from scratch;
- a run not started yet, or started and not finished, adopts a finished run of the same
  computation (or of the same training) from another sweep of the output root instead of
  computing it again (:mod:`myomorph.experiments.reuse`), unless ``reuse=False`` (CLI
  ``--no-reuse``).

A run's failure is recorded in its ``error.json`` and never stops the sweep. When the process
computing a run dies (segfault, out of memory), the driver records ``error.json`` for it
(``WorkerDied``); runs that were only queued, or stopped by SIGTERM, are resubmitted.
"""

from __future__ import annotations

import contextlib
import hashlib
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from myomorph.rundir import RunContext, RunLocked, run_in_dir, store
from myomorph.rundir.run import UNRECORDED, error_info

from .backends import BACKENDS, WorkerDied, make_backend
from .learners import get_learner, learner_report_defaults
from .reuse import adopt, adoptable, find_source, finished_runs
from .spec import RunSpec, Spec, load_spec, resolve_budget


@dataclass
class RunStatus:
    run_id: str
    cell: dict
    seed: int
    status: str  # one of store.STATUSES
    dir: Path
    error: str | None = None


@dataclass
class SweepResult:
    name: str
    dir: Path
    quick: bool
    runs: list[RunStatus] = field(default_factory=list)

    @property
    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in store.STATUSES}
        for r in self.runs:
            out[r.status] += 1
        return out

    @property
    def count_text(self) -> str:
        """``N runs: a done, b pending``: the statuses that occur, in ``store.STATUSES`` order."""
        counts = ", ".join(f"{n} {s}" for s, n in self.counts.items() if n)
        return f"{len(self.runs)} runs: {counts}"

    @property
    def ok(self) -> bool:
        """Every run of the spec is finished."""
        return all(r.status == "done" for r in self.runs)

    def __str__(self) -> str:
        return f"sweep {self.name} ({self.dir}): {self.count_text}"


def _describe(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _learner_of(record: dict):
    def call(config: dict, run: RunContext) -> dict:
        return get_learner(record["learner"])(config, run)

    return call


def execute_run(record: dict, sweep_dir: str, quick: bool, invocation: str, restart: bool = False) -> dict:
    """Compute one run in this process (any backend calls this). Never raises an Exception.

    Returns ``{"run_id", "status": "done"|"failed"|"running"|"skipped", ...}``. The run
    directory is written by ``myomorph.rundir.run_in_dir``; ``restart`` discards its result,
    checkpoint and metrics first.
    """
    run_dir = Path(sweep_dir) / record["run_id"]
    out = {"run_id": record["run_id"]}
    if not restart and store.has_result(run_dir):
        return {**out, "status": "skipped"}
    try:
        done = run_in_dir(run_dir, record, _learner_of(record), quick=quick, invocation=invocation, restart=restart)
    except RunLocked:
        return {**out, "status": "running"}
    except Exception as exc:  # recorded in error.json and events.jsonl by run_in_dir
        failed = {**out, "status": "failed", "error": _describe(exc)}
        if getattr(exc, UNRECORDED, None):  # ... unless the directory cannot be written
            failed[UNRECORDED] = getattr(exc, UNRECORDED)
        return failed
    if done["status"] == "skipped":  # finished by another runner meanwhile
        return {**out, "status": "skipped"}
    return {**out, "status": "done", "wall_s": done["wall_s"]}


def _started_here(run_dir: Path, invocation: str, wait_s: float = 10.0) -> bool:
    """Whether an attempt of this invocation started and then died without a trace.

    Waits (up to ``wait_s``) for the attempt's process to let go of the run's lock first:
    a pool reports its breakage before the workers it stops have recorded an interruption.
    """
    deadline = time.monotonic() + wait_s
    while store.is_locked(run_dir) and time.monotonic() < deadline:
        time.sleep(0.02)
    events = store.read_events(run_dir)
    return bool(events) and events[-1]["event"] in ("start", "resume") and events[-1].get("invocation") == invocation


def sweep_statuses(runs: list[RunSpec], sweep_dir: Path) -> list[RunStatus]:
    out = []
    for run in runs:
        run_dir = sweep_dir / run.run_id
        status = store.run_status(run_dir)
        error = None
        if status == "failed":
            try:
                info = store.read_json(run_dir / store.ERROR, {})
                error = f"{info.get('type')}: {info.get('message')}"
            except store.CorruptFile as exc:
                error = str(exc)
        out.append(RunStatus(run.run_id, run.cell, run.seed, status, run_dir, error))
    return out


def _write_sweep(
    spec: Spec,
    sweep_dir: Path,
    quick: bool,
    runs: list[RunSpec],
    report: dict,
    budget: str | None = None,
    unwritable: dict[str, str] | None = None,
) -> SweepResult:
    budget = resolve_budget(quick, budget)
    statuses = sweep_statuses(runs, sweep_dir)
    for st in statuses:  # failures their own directories could not record
        if unwritable and st.run_id in unwritable and st.status != "done":
            st.status, st.error = "failed", unwritable[st.run_id]
    result = SweepResult(spec.sweep_name(budget=budget), sweep_dir, quick, statuses)
    store.atomic_write_json(
        sweep_dir / "sweep.json",
        {
            "name": result.name,
            "spec": spec.name,
            "description": spec.description,
            "learner": spec.learner,
            "quick": quick,
            "budget": budget,
            "axes": list(spec.grid),
            "spec_sha256": hashlib.sha256(spec.text.encode()).hexdigest(),
            "updated": time.time(),
            "report": report,
            "counts": result.counts,
            "runs": [
                {"run_id": r.run_id, "cell": r.cell, "seed": r.seed, "status": r.status, "error": r.error}
                for r in result.runs
            ],
        },
    )
    return result


def _record_driver_error(run_dir: Path, exc: BaseException, invocation: str) -> dict:
    """Record a failure the run could not record itself (its process died)."""
    out = {"run_id": run_dir.name, "status": "failed", "error": _describe(exc)}
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        store.atomic_write_json(run_dir / store.ERROR, error_info(exc, recorded_by="driver"))
        store.append_event(run_dir, "failed", invocation=invocation, error=_describe(exc))
    except OSError as write_error:
        out[UNRECORDED] = f"the run directory cannot be written ({_describe(write_error)})"
    return out


def _record_in_sweep(sweep_dir: Path, outcome: dict, invocation: str, log: Callable[[str], None]) -> str:
    """A run failed and its directory cannot be written: record it in the sweep's events."""
    why = f"{outcome['error']}; {outcome[UNRECORDED]}"
    where = sweep_dir / store.EVENTS
    try:
        store.append_event(
            sweep_dir,
            "run_unwritable",
            run_id=outcome["run_id"],
            invocation=invocation,
            error=outcome["error"],
            reason=outcome[UNRECORDED],
        )
    except OSError as exc:
        where = f"nowhere on disk ({_describe(exc)})"
    log(
        f"warning: run {outcome['run_id']} failed and its directory cannot be written "
        f"({outcome[UNRECORDED]}); recorded in {where}; the sweep goes on"
    )
    return why


def _adopt_pending(
    statuses: list[RunStatus],
    by_id: dict[str, RunSpec],
    restart: set[str],
    root: Path,
    sweep_dir: Path,
    log: Callable[[str], None],
    retry_failed: bool = True,
) -> int:
    """Adopt finished runs of other sweeps under ``root`` for this sweep's runs not started
    yet, and for its unfinished ones (``partial``; ``failed`` too when ``retry_failed``: they
    would be computed again anyway); returns how many were adopted."""
    unfinished = {"partial", "failed"} if retry_failed else {"partial"}

    def replaces(st: RunStatus) -> str | None:
        return st.status if st.status in unfinished else None

    todo = [
        st
        for st in statuses
        if st.run_id not in restart and ((st.status == "pending" and adoptable(st.dir)) or st.status in unfinished)
    ]
    sources = finished_runs(root, exclude=sweep_dir) if todo else []
    adopted = 0
    for st in todo:
        record = by_id[st.run_id].record()
        found = find_source(record, sources)
        if found is None:
            continue
        source, kind = found
        try:
            adopt(record, st.dir, source, kind, replace=replaces(st))
        except OSError as exc:  # e.g. another runner created the run meanwhile: compute it as usual
            log(f"{st.run_id}: not adopted from {source.dir} ({_describe(exc)}); computing it")
            continue
        adopted += 1
        then = "done" if kind == "run" else "resumes from its finished training"
        instead = f", instead of resuming its {st.status} attempt" if replaces(st) else ""
        log(f"{st.run_id}: adopted the {kind} of {source.dir.parent.name}/{source.dir.name} ({then}{instead})")
    return adopted


def _log_to_stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_spec(
    spec: str | Path | Spec,
    out: str | Path,
    quick: bool = False,
    backend: str = "process",
    workers: int | None = None,
    address: str | None = None,
    *,
    retry_failed: bool = True,
    log: Callable[[str], None] | None = _log_to_stderr,
    restart_runs: list[str] | tuple[str, ...] = (),
    budget: str | None = None,
    reuse: bool = True,
) -> SweepResult:
    """Run (or continue) a sweep into ``OUT/<spec name>[-quick|-medium]/`` and return its status.

    Args:
        spec: a spec path, a shipped spec's name, or a ``Spec``.
        out: the output root.
        quick: apply the spec's ``[quick]`` overrides (the sweep goes to ``<name>-quick``);
            the same as ``budget="quick"``.
        budget: ``quick``, ``medium`` or ``paper`` (default: ``paper``, or ``quick`` with
            ``quick=True``): the spec's override table of that name.
        backend: ``serial``, ``process`` (local pool, the default) or ``ray``.
        workers: pool size / local Ray cluster CPUs (default: all cores).
        address: Ray cluster address (``ray.init(address=...)``); None starts a local one
            unless Ray is already initialised.
        retry_failed: recompute runs that failed before (default); False leaves them failed.
        restart_runs: ids of runs to compute again from the start (their result, checkpoint
            and metrics are discarded first), e.g. one whose checkpoint is corrupt.
        reuse: let runs not started yet, and unfinished ones, adopt finished runs (or
            trainings) of other sweeps in ``out`` (:mod:`myomorph.experiments.reuse`).
        log: where progress lines go (None: silent).
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a positive int or None, got {workers!r}")
    log = log or (lambda msg: None)
    spec = load_spec(spec)
    budget = resolve_budget(quick, budget)
    quick = budget == "quick"
    runs = spec.expand(budget=budget)
    report = {**learner_report_defaults(get_learner(spec.learner)), **spec.report}
    sweep_dir = Path(out) / spec.sweep_name(budget=budget)
    sweep_dir.mkdir(parents=True, exist_ok=True)
    store.atomic_write_bytes(sweep_dir / "spec.toml", spec.text.encode())
    by_id = {r.run_id: r for r in runs}
    restart = set(restart_runs)
    unknown = sorted(restart - set(by_id))
    if unknown:
        raise ValueError(
            f"--restart-run: no run {', '.join(unknown)} in {spec.sweep_name(budget=budget)}"
            f" (its runs: {', '.join(sorted(by_id))})"
        )
    skip = {"done", "running"} | (set() if retry_failed else {"failed"})
    statuses = sweep_statuses(runs, sweep_dir)
    if reuse and _adopt_pending(statuses, by_id, restart, Path(out), sweep_dir, log, retry_failed):
        statuses = sweep_statuses(runs, sweep_dir)
    todo = [st for st in statuses if st.status not in skip or st.run_id in restart]
    found = ", ".join(f"{n} {s}" for s, n in SweepResult("", sweep_dir, quick, statuses).counts.items() if n)
    log(
        f"{spec.sweep_name(budget=budget)}: {len(runs)} runs ({found}); {len(runs) - len(todo)} "
        f"skipped, {len(todo)} to compute on {backend} -> {sweep_dir}"
    )
    _write_sweep(spec, sweep_dir, quick, runs, report, budget)
    invocation = uuid.uuid4().hex
    tasks = [(by_id[st.run_id].record(), str(sweep_dir), quick, invocation, st.run_id in restart) for st in todo]
    finished, last_write, max_rounds = 0, time.monotonic(), len(tasks)
    unwritable: dict[str, str] = {}  # run id -> its failure, where its directory cannot hold it
    try:
        backend_cm = make_backend(backend, workers, address) if tasks else contextlib.nullcontext()
        with backend_cm as be:
            for round_ in range(max_rounds + 1):
                if not tasks:
                    break
                retry = []
                for task, outcome in be.run(execute_run, tasks):
                    run_dir = sweep_dir / task[0]["run_id"]
                    if isinstance(outcome, BaseException):
                        if (
                            isinstance(outcome, WorkerDied)
                            and round_ < max_rounds
                            and not _started_here(run_dir, invocation)
                        ):
                            retry.append(task)  # never started, or stopped cleanly: resubmit
                            continue
                        outcome = _record_driver_error(run_dir, outcome, invocation)
                    if outcome.get(UNRECORDED):
                        unwritable[run_dir.name] = _record_in_sweep(sweep_dir, outcome, invocation, log)
                    finished += 1
                    note = outcome.get("error") or (f"{outcome['wall_s']:.1f} s" if "wall_s" in outcome else "")
                    log(f"[{finished}/{len(todo)}] {run_dir.name}: {outcome['status']} {note}")
                    if time.monotonic() - last_write > 1.0:
                        _write_sweep(spec, sweep_dir, quick, runs, report, budget, unwritable)
                        last_write = time.monotonic()
                tasks = retry
    finally:
        result = _write_sweep(spec, sweep_dir, quick, runs, report, budget, unwritable)
    log(str(result))
    return result
