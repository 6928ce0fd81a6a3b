"""Finished runs that a sweep adopts instead of computing them again.

Studies share runs: Fig. 4's muscle and torque RL runs are Fig. 3's precise-reaching runs, and
Fig. 8's runs train exactly as Fig. 3's do before they evaluate the policy under loads. When
:func:`~myomorph.experiments.runner.run_spec` is about to compute a run that has no directory
yet, it looks for a finished run of the same computation among the other sweeps of the output
root (``OUT/*/<run>``) and adopts it:

* **the same run** (the same learner function, seed and resolved config; the run id's hash
  is then the same too, except where one config spells out an env default the other leaves
  out, below): every file is copied and the run is done;
* **the same training** (the learner declares ``evaluation_keys`` and ``trains_as`` with
  :func:`~myomorph.experiments.learners.learner`, and the two configs differ only in those
  keys): the learner's ``training_files`` (checkpoint, metrics, policy) are copied, and the
  run then resumes from the finished training's checkpoint, which leaves only the evaluation
  to compute. Resuming is exact (the trainer's checkpoints are), so the result is the one a
  run from scratch would give.

An ``env_kwargs`` entry that only spells out the env's own default (``timestep`` equal to the
body's MJCF time step, ``frame_skip`` equal to the body's: :func:`myomorph.envs.env_defaults`)
builds the very same env, so for adoption it counts as absent (:func:`without_env_defaults`):
the time-step ablation's 5 ms cell is Fig. 3's precise-reaching run (tested bit-identical). Run
ids still hash the config as written.

Only a source whose run id still matches its record under today's body defaults is adopted: the
id hashes the defaults a body's domain adds (a torque limit, a gain range), so a run computed
before such a default changed is never taken for a new one. As with a sweep's own finished runs
(which the runner skips), a code change that changes numbers without changing a config or a
default is not detected: each run's ``versions.json`` records the code it ran (git commit).

The adopted run's ``events.jsonl`` starts with the source's events and records an
``adopted`` event (``from``: the source directory, ``kind``: ``run`` or ``training``), so its
origin stays visible; ``config.json`` is the adopting sweep's own record.

A run of the sweep that was started but not finished (``partial``: interrupted, or ``failed``
when failed runs are retried) also adopts a finished source: resuming it would compute what the
source holds already, at the cost of the rest of its training (an RL run: up to an hour). Its
own events stay in the log, after the source's, and the ``adopted`` event says what it replaced
(``replaced``: ``partial`` or ``failed``). A run being computed (locked by a live process) and a
finished run are never replaced. ``myomorph run --no-reuse`` and ``myomorph reproduce
--no-reuse`` compute everything themselves.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from myomorph.rundir import store

from .learners import LearnerError, get_learner
from .spec import body_defaults, canonical_json, run_id

#: Files of a run directory that are the run's own bookkeeping, never copied.
_BOOKKEEPING = (store.CONFIG, store.EVENTS, store.LOCK, store.ERROR)
#: What a run directory may hold and still adopt: an attempt that stopped before it wrote
#: anything but its record (and its lock file, which stays behind).
_BEFORE_ANY_WORK = {store.CONFIG, store.EVENTS, store.VERSIONS, store.LOCK}


@dataclass(frozen=True)
class Source:
    """A finished run another sweep may adopt."""

    dir: Path
    run_key: tuple
    training_key: tuple | None


def _where(fn) -> str:
    return f"{fn.__module__}:{fn.__qualname__}"


def without_env_defaults(config: dict) -> dict:
    """``config`` with the ``env_kwargs`` entries that equal the env's own defaults left out,
    and ``env_kwargs`` None (the learners' default: no keyword arguments) when nothing else is
    left: the env is the same either way. Only ``timestep`` and ``frame_skip`` of a registered
    task are compared; a config of no registered task is returned as it is."""
    from myomorph.envs import TASKS, env_defaults

    kwargs, task = config.get("env_kwargs"), config.get("task")
    if not isinstance(kwargs, dict) or not isinstance(task, str) or task not in TASKS:
        return config
    defaults = env_defaults(task)
    kept = {k: v for k, v in kwargs.items() if not (k in defaults and _same_number(v, defaults[k]))}
    return {**config, "env_kwargs": kept or None}


def _same_number(value, default) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and float(value) == float(default)


def run_key(learner: str, seed: int, config: dict) -> tuple | None:
    """What makes two runs the same computation: the learner function, seed and config (env
    defaults spelled out or not, :func:`without_env_defaults`)."""
    try:
        fn = get_learner(learner)
    except LearnerError:
        return None
    return (_where(fn), int(seed), canonical_json(without_env_defaults(config)))


def training_key(learner: str, seed: int, config: dict) -> tuple | None:
    """What makes two runs' trainings the same (None for learners without ``trains_as``):
    the training learner, the seed and the config without the ``evaluation_keys``."""
    try:
        fn = get_learner(learner)
        trains_as = getattr(fn, "trains_as", None)
        if trains_as is None:
            return None
        trainer = get_learner(trains_as)
    except LearnerError:
        return None
    drop = set(getattr(fn, "evaluation_keys", ()))
    kept = {k: v for k, v in without_env_defaults(config).items() if k not in drop}
    return (_where(trainer), int(seed), canonical_json(kept))


def is_current(record: dict) -> bool:
    """Whether a stored run's id is the one its learner, config and seed get today, with the
    body's defaults of today (the hash after the id's last ``-``)."""
    try:
        today = run_id(record["learner"], record["config"], record["seed"], body=body_defaults(record["config"]))
    except (KeyError, TypeError, ValueError):
        return False
    return today.rsplit("-", 1)[-1] == str(record.get("run_id", "")).rsplit("-", 1)[-1]


def finished_records(root: Path) -> Iterator[tuple[Path, dict]]:
    """``(run directory, record)`` of each finished run in the sweeps under ``root``
    (``root/<sweep>/<run>/``) whose ``config.json`` reads as a record (a dict with ``learner``,
    ``seed`` and a ``config`` dict); unreadable or corrupt ones are passed over."""
    for config_path in sorted(Path(root).glob(f"*/*/{store.CONFIG}")):
        run_dir = config_path.parent
        if not store.has_result(run_dir):
            continue
        try:
            record = store.read_json(config_path)
        except (store.CorruptFile, OSError):
            continue
        if isinstance(record, dict) and {"learner", "seed"} <= record.keys() and isinstance(record.get("config"), dict):
            yield run_dir, record


def finished_runs(root: Path, exclude: Path | None = None) -> list[Source]:
    """The finished runs in the sweeps under ``root`` (``root/<sweep>/<run>/``), except those
    of the sweep directory ``exclude``. Unreadable or corrupt records, and runs whose id no
    longer matches their record (:func:`is_current`), are passed over."""
    out = []
    excluded = Path(exclude).resolve() if exclude is not None else None
    for run_dir, record in finished_records(root):
        if run_dir.parent.resolve() == excluded or not is_current(record):
            continue
        key = run_key(record["learner"], record["seed"], record["config"])
        if key is not None:
            out.append(Source(run_dir, key, training_key(record["learner"], record["seed"], record["config"])))
    return out


def find_source(record: dict, sources: list[Source]) -> tuple[Source, str] | None:
    """The run ``record`` can adopt, and how (``"run"`` or ``"training"``), or None."""
    key = run_key(record["learner"], record["seed"], record["config"])
    for source in sources:
        if key is not None and source.run_key == key:
            return source, "run"
    tkey = training_key(record["learner"], record["seed"], record["config"])
    for source in sources:
        if tkey is not None and source.training_key == tkey:
            return source, "training"
    return None


def _event_log(run_dir: Path) -> bytes:
    """A run directory's ``events.jsonl`` as it is (empty if it has none)."""
    path = Path(run_dir) / store.EVENTS
    return path.read_bytes() if path.exists() else b""


def adoptable(run_dir: Path) -> bool:
    """Whether ``run_dir`` is new, or holds only the record of an attempt that did no work."""
    run_dir = Path(run_dir)
    return not run_dir.exists() or {p.name for p in run_dir.iterdir()} <= _BEFORE_ANY_WORK


def adopt(record: dict, run_dir: Path, source: Source, kind: str, replace: str | None = None) -> None:
    """Fill ``run_dir`` from ``source``: every file for ``kind == "run"``, the learner's
    ``training_files`` for ``kind == "training"``; then this run's ``config.json``, and the
    events: the source's, this directory's own, an ``adopted`` one.

    ``run_dir`` must be :func:`adoptable`, unless ``replace`` names the unfinished work it holds
    (``"partial"`` or ``"failed"``, its :func:`~myomorph.rundir.store.run_status`): that work is
    then discarded. Either way it happens under the run's lock: a run a live process holds
    (another runner over the same root, which may have just started computing it) is refused,
    and so is one that has finished meanwhile.

    The files are gathered in a sibling directory that then replaces ``run_dir`` in one rename,
    so an adoption that is killed half-way leaves the run as it was (and a stray
    ``.<run>.adopting`` directory, which the next adoption clears)."""
    run_dir = Path(run_dir)
    if replace not in (None, "partial", "failed"):
        raise ValueError(f"adopt: replace must be None, 'partial' or 'failed', got {replace!r}")
    if replace is None and not adoptable(run_dir):
        raise FileExistsError(f"{run_dir} holds work of its own: a run is adopted only into a new directory")
    run_dir.mkdir(parents=True, exist_ok=True)
    lock = store.RunLock(run_dir)
    if not lock.acquire():
        raise FileExistsError(f"{run_dir} is being computed by another process: not adopted")
    try:
        if store.has_result(run_dir):
            raise FileExistsError(f"{run_dir} has finished meanwhile: not replaced")
        if replace is None and not adoptable(run_dir):  # another runner wrote to it meanwhile
            raise FileExistsError(f"{run_dir} holds work of its own: a run is adopted only into a new directory")
        _adopt(record, run_dir, source, kind, replace)
    finally:
        lock.release()


def _adopt(record: dict, run_dir: Path, source: Source, kind: str, replaced: str | None) -> None:
    own_events = _event_log(run_dir)
    staging = run_dir.with_name(f".{run_dir.name}.adopting")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    if kind == "run":
        names = [p.name for p in source.dir.iterdir() if p.name not in _BOOKKEEPING]
    else:
        training = getattr(get_learner(record["learner"]), "training_files", ())
        names = [n for n in training if (source.dir / n).exists()]
    for name in names:
        src = source.dir / name
        if src.is_dir():
            shutil.copytree(src, staging / name)
        else:
            shutil.copy2(src, staging / name)
    store.atomic_write_json(staging / store.CONFIG, store.to_jsonable(record))
    store.atomic_write_bytes(staging / store.EVENTS, _event_log(source.dir) + own_events)
    extra = {"replaced": replaced} if replaced else {}
    store.append_event(staging, "adopted", kind=kind, **{"from": str(source.dir)}, **extra)
    if run_dir.exists():  # the record of an attempt that did no work, or the work `replaced` names
        shutil.rmtree(run_dir)
    staging.rename(run_dir)
