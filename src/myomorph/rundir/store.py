"""The run store: one directory per run, and the small file primitives it is built from.

Every learner's run directory is written through these primitives and ``RunContext``: the
runner's runs, ``myomorph train`` and ``myomorph.rl.train(out_dir=...)`` alike.

Layout of a sweep directory ``OUT/<spec name>[-quick]/``::

    spec.toml          copy of the spec that was run (the last invocation's)
    sweep.json         sweep summary: every run of the spec and its status
    events.jsonl       sweep events: runs whose failure their own directory could not hold
    <run id>/
        config.json    the run: learner, seed, grid cell, resolved learner config
        versions.json  python, platform, package versions, myomorph source and git commit
        events.jsonl   one line per attempt event (start, resume, done, failed, interrupted)
        metrics.csv    rows appended by ``RunContext.log_metrics``
        checkpoint.pkl latest checkpoint (atomic replace; a pickle: for resuming your own runs)
        policy.pt      MPO runs: the weights-only policy (play, load_policy; safe to share)
        result.json    written last, atomically: its presence marks the run as finished
        error.json     the last failure (type, message, traceback); removed on a retry
        lock           ``flock``-ed while a process computes the run (holder pid and host inside)

A run's status is derived from these files only (``run_status``), so any process, including a
second runner or the report, sees the same truth.
"""

from __future__ import annotations

import fcntl
import functools
import json
import os
import platform
import socket
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

RESULT = "result.json"
ERROR = "error.json"
CONFIG = "config.json"
VERSIONS = "versions.json"
EVENTS = "events.jsonl"
METRICS = "metrics.csv"
CHECKPOINT = "checkpoint.pkl"
#: Suffix of a learner phase's own checkpoint, ``<phase>.ckpt.pkl`` (e.g. MPC's closed loop after
#: a checkpointed warm start); discarded with the run's checkpoint on restart.
PHASE_CHECKPOINT_SUFFIX = ".ckpt.pkl"
LOCK = "lock"

__all__ = [
    "CHECKPOINT",
    "PHASE_CHECKPOINT_SUFFIX",
    "CONFIG",
    "ERROR",
    "EVENTS",
    "LOCK",
    "METRICS",
    "RESULT",
    "STATUSES",
    "VERSIONS",
    "CorruptFile",
    "RunLock",
    "append_event",
    "atomic_write_bytes",
    "atomic_write_json",
    "has_result",
    "is_locked",
    "read_events",
    "read_json",
    "recovery_advice",
    "run_status",
    "to_jsonable",
    "versions",
]

#: Statuses a run can have, derived from its directory.
STATUSES = ("done", "failed", "running", "partial", "pending")


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars and arrays, tuples and paths into plain JSON types."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__} {obj!r}")


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary file beside ``path``, fsync it, then ``os.replace``.

    A reader sees the old file or the new one, never a part; a failed write removes its
    temporary file and raises.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:  # a full disk, a read-only directory, a kill: leave no temp file
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    _fsync_dir(path.parent)


def atomic_write_json(path: Path, obj: Any) -> None:
    """``atomic_write_bytes`` of ``obj`` as indented JSON (numpy values converted)."""
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False) + "\n"
    atomic_write_bytes(path, text.encode())


class CorruptFile(ValueError):
    """A run-directory file that cannot be read back; the message names it and what to do."""


def recovery_advice(path: Path) -> str:
    """What to do about a damaged file of a run directory (or of a sweep directory)."""
    path = Path(path)
    if path.name == "sweep.json":
        return "the next `myomorph run` of its spec rewrites it; or delete it to report every run directory found there"
    run_dir = path.parent
    if (run_dir.parent / "sweep.json").exists():
        return (
            f"rerun the sweep with `--restart-run {run_dir.name}`, or delete {run_dir}, to "
            "compute this run again from the start"
        )
    return f"delete {run_dir} (or use another directory) to compute this run again from the start"


def read_json(path: Path, default: Any = None) -> Any:
    """The JSON in ``path``, or ``default`` when there is no such file.

    Raises:
        CorruptFile: the file is not valid JSON (torn, truncated, edited); the message names
            it and says what to do.
    """
    try:
        text = Path(path).read_bytes().decode()
        return json.loads(text)
    except FileNotFoundError:
        return default
    except (ValueError, UnicodeDecodeError) as exc:
        raise CorruptFile(f"{path}: corrupt JSON ({exc}); {recovery_advice(path)}") from exc


def has_result(run_dir: Path) -> bool:
    """Whether the run finished: its ``result.json`` exists and holds a JSON object."""
    try:
        return isinstance(json.loads((Path(run_dir) / RESULT).read_bytes().decode()), dict)
    except FileNotFoundError:
        return False
    except (ValueError, UnicodeDecodeError):
        return False


def append_event(run_dir: Path, event: str, **fields: Any) -> None:
    """Append one JSON line to the run's event log (flushed)."""
    row = {"event": event, "time": time.time(), "host": socket.gethostname(), "pid": os.getpid()}
    row.update(fields)
    with open(Path(run_dir) / EVENTS, "a") as f:
        f.write(json.dumps(to_jsonable(row)) + "\n")


def read_events(run_dir: Path) -> list[dict]:
    try:
        lines = (Path(run_dir) / EVENTS).read_text().splitlines()
    except FileNotFoundError:
        return []
    out = []
    for line in lines:
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # a line cut by a kill
            continue
    return out


class RunLock:
    """An exclusive, non-blocking ``flock`` on ``<run dir>/lock``.

    The kernel drops the lock when the holding process dies (SIGKILL included), so a lock is
    never stale. The file stays behind and names its last holder. flock works on local file
    systems and on Linux NFS clients (emulated with POSIX locks).
    """

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / LOCK
        self._fd: int | None = None

    def acquire(self) -> bool:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        info = {"pid": os.getpid(), "host": socket.gethostname(), "since": time.time()}
        os.write(fd, json.dumps(info).encode())
        self._fd = fd
        return True

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def is_locked(run_dir: Path) -> bool:
    """Whether some live process holds the run's lock."""
    try:
        fd = os.open(Path(run_dir) / LOCK, os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing drops a lock taken here
    return False


def run_status(run_dir: Path) -> str:
    """``done`` | ``running`` | ``failed`` | ``partial`` (interrupted, resumable) | ``pending``."""
    run_dir = Path(run_dir)
    if has_result(run_dir):  # a corrupt result.json does not count
        return "done"
    if is_locked(run_dir):
        return "running"
    if (run_dir / ERROR).exists():
        return "failed"
    if (run_dir / CHECKPOINT).exists() or (run_dir / METRICS).exists():
        return "partial"
    return "pending"


_DISTRIBUTIONS = ("numpy", "mujoco", "torch", "cma", "gymnasium", "matplotlib", "nlopt", "ray")


@functools.lru_cache(maxsize=1)
def versions() -> dict:
    """Versions of the interpreter, platform and packages (read from metadata, nothing imported)."""
    out: dict[str, Any] = {
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "machine": platform.machine(),
    }
    for dist in _DISTRIBUTIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    src = Path(__file__).resolve().parent.parent  # the myomorph package (not imported here:
    # this module sits below every other layer; importing it has imported myomorph already)
    out["myomorph"] = getattr(sys.modules.get("myomorph"), "__version__", "unknown")
    out["myomorph_path"] = str(src)
    out.update(_git_state(src))
    return out


def _git_state(where: Path) -> dict:
    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-C", str(where), *args], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--", "."))
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"myomorph_git": commit, "myomorph_git_dirty": dirty}
