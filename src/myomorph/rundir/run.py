"""Compute one run in its directory: lock, record, versions, events, ``RunContext``, result.

``run_in_dir`` is the one place that turns a learner call into a run directory. The sweep
runner calls it for every run, ``myomorph train`` and ``myomorph.rl.train(out_dir=...)`` for
their single run, so every run directory has the same files and the same guarantees.
"""

from __future__ import annotations

import copy
import json
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Callable

from . import store
from .context import RunContext

Learner = Callable[[dict, RunContext], dict]


class RunLocked(RuntimeError):
    """Another live process holds the run directory's lock."""


UNRECORDED = "unrecorded"
"""Attribute set on an exception whose failure could not be written into the run directory
(its value says why); the caller must record the failure elsewhere."""


def _record_failure(run_dir: Path, exc: BaseException, invocation: str, wall: float) -> None:
    try:
        store.atomic_write_json(run_dir / store.ERROR, error_info(exc, wall_s=wall))
        store.append_event(run_dir, "failed", invocation=invocation, wall_s=wall, error=_describe(exc))
    except OSError as write_error:
        setattr(exc, UNRECORDED, f"the run directory cannot be written ({_describe(write_error)})")


def _describe(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def error_info(exc: BaseException, **extra: Any) -> dict:
    """The ``error.json`` record of an exception: type, message, traceback, time."""
    return {
        "type": type(exc).__name__,
        "message": str(exc),
        "traceback": "".join(traceback.format_exception(exc)),
        "time": time.time(),
        **extra,
    }


def _lock_holder(run_dir: Path) -> str:
    try:
        info = json.loads((run_dir / store.LOCK).read_text())
        return f"pid {info.get('pid')} on {info.get('host')}"
    except (OSError, ValueError):
        return "another process"


def write_record(run_dir: Path, record: dict, extendable: tuple[str, ...] = ()) -> dict:
    """Write ``config.json``, or check that the one there describes the same run.

    A stored record that differs only in the config keys named in ``extendable`` (e.g. a
    larger ``steps`` target) is replaced: the old ``result.json`` becomes ``result.prev.json``
    and an ``extended`` event is logged. Returns the changed keys ({} when none).

    Raises:
        ValueError: the directory holds another run (the message names the differing keys).
    """
    run_dir = Path(run_dir)
    path = run_dir / store.CONFIG
    new = store.to_jsonable(record)
    old = store.read_json(path)
    if old is None:
        store.atomic_write_json(path, new)
        return {}
    if old == new:
        return {}
    old_cfg, new_cfg = old.get("config", {}), new.get("config", {})
    differ = sorted(k for k in set(old) | set(new) if k != "config" and old.get(k) != new.get(k))
    differ += sorted(f"config.{k}" for k in set(old_cfg) | set(new_cfg) if old_cfg.get(k) != new_cfg.get(k))
    if all(d.startswith("config.") and d[7:] in extendable for d in differ):
        changes = {d[7:]: [old_cfg.get(d[7:]), new_cfg.get(d[7:])] for d in differ}
        store.atomic_write_json(path, new)
        if (run_dir / store.RESULT).exists():
            os.replace(run_dir / store.RESULT, run_dir / "result.prev.json")
        store.append_event(run_dir, "extended", changes=changes)
        return changes
    raise ValueError(
        f"{path} describes another run than {record['run_id']}: it holds a run "
        f"with other settings (differing: {', '.join(differ)}); use another "
        f"directory, or {store.recovery_advice(path)}"
    )


def _clear(run_dir: Path) -> None:
    for name in (store.RESULT, store.CHECKPOINT, store.METRICS, store.ERROR, store.CONFIG):
        (run_dir / name).unlink(missing_ok=True)
    for phase in run_dir.glob("*" + store.PHASE_CHECKPOINT_SUFFIX):
        phase.unlink()
    store.append_event(run_dir, "restart")


def run_in_dir(
    run_dir: str | Path,
    record: dict,
    fn: Learner,
    *,
    quick: bool = False,
    invocation: str = "",
    extendable: tuple[str, ...] = (),
    restart: bool = False,
) -> dict:
    """Compute (or resume, or just report) one run in ``run_dir``, holding its lock.

    Args:
        run_dir: the run directory (created).
        record: ``{"run_id", "learner", "seed", "cell", "config", ...}``, stored as
            ``config.json``; ``fn`` gets a copy of ``record["config"]``.
        fn: the learner ``fn(config, run: RunContext) -> dict``; its dict becomes
            ``result.json``.
        quick: passed to the ``RunContext``.
        invocation: an id of the calling invocation, written into the events.
        extendable: config keys whose change continues the run (see ``write_record``).
        restart: discard the directory's result, checkpoint and metrics first.

    Returns:
        ``{"status": "done" | "skipped", "result": dict, "wall_s": float}``; ``skipped``
        when ``result.json`` was already there (its content is returned).

    Raises:
        RunLocked: another live process computes this run.
        ValueError: ``config.json`` describes another run.
        Exception: whatever ``fn`` raised, after recording ``error.json`` and a ``failed``
            event. When those cannot be written (or the directory cannot be made or locked),
            the exception carries the reason in its ``unrecorded`` attribute.
    """
    run_dir = Path(run_dir)
    lock = store.RunLock(run_dir)
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        acquired = lock.acquire()
    except OSError as exc:
        setattr(exc, UNRECORDED, f"the run directory cannot be written ({_describe(exc)})")
        raise
    if not acquired:
        raise RunLocked(f"{run_dir} is being computed by {_lock_holder(run_dir)}; wait for it to finish or stop it")
    t0 = time.monotonic()
    try:
        if restart:
            _clear(run_dir)
        if extendable:
            write_record(run_dir, record, extendable)
        if (run_dir / store.RESULT).exists() and not store.has_result(run_dir):
            os.replace(run_dir / store.RESULT, run_dir / "result.corrupt.json")
            store.append_event(run_dir, "result_corrupt", action="resume", moved_to="result.corrupt.json")
            print(
                f"[{record['run_id']}] warning: {run_dir / store.RESULT} is corrupt (moved to "
                "result.corrupt.json); the run resumes from its checkpoint",
                file=sys.stderr,
                flush=True,
            )
        if store.has_result(run_dir):
            return {"status": "skipped", "result": store.read_json(run_dir / store.RESULT), "wall_s": 0.0}
        write_record(run_dir, record)
        try:
            stored_versions = store.read_json(run_dir / store.VERSIONS)
        except store.CorruptFile:
            store.append_event(run_dir, "versions_corrupt", action="rewrite")
            stored_versions = None
        if stored_versions is None:
            store.atomic_write_json(run_dir / store.VERSIONS, store.versions())
        elif stored_versions != store.to_jsonable(store.versions()):
            store.append_event(run_dir, "versions_changed", now=store.versions())
        if (run_dir / store.ERROR).exists():
            os.replace(run_dir / store.ERROR, run_dir / "error.prev.json")
        resume = (run_dir / store.CHECKPOINT).exists()
        store.append_event(run_dir, "resume" if resume else "start", invocation=invocation)
        ctx = RunContext(run_dir, record["seed"], run_id=record["run_id"], quick=quick)
        result = fn(copy.deepcopy(record["config"]), ctx)
        if not isinstance(result, dict):
            raise TypeError(f"learner {record.get('learner')!r} returned {type(result).__name__}, not a dict")
        store.atomic_write_json(run_dir / store.RESULT, result)
        wall = time.monotonic() - t0
        store.append_event(run_dir, "done", invocation=invocation, wall_s=wall, metrics_rows=ctx.metrics_rows)
        return {"status": "done", "result": result, "wall_s": wall}
    except Exception as exc:
        _record_failure(run_dir, exc, invocation, time.monotonic() - t0)
        raise
    except BaseException as exc:  # Ctrl-C, SIGTERM in a pool worker: resumable, not failed
        store.append_event(run_dir, "interrupted", invocation=invocation, reason=type(exc).__name__)
        raise
    finally:
        lock.release()
