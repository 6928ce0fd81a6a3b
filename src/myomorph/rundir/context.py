"""``RunContext``: what the runner hands a learner (directory, seeds, metrics, checkpoints)."""

from __future__ import annotations

import csv
import hashlib
import io
import os
import pickle
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from myomorph.progress import format_duration

from . import store

_CHECKPOINT_FORMAT = 1


Stream = int | str | tuple


def _stream_key(stream: int | str) -> int:
    if isinstance(stream, (int, np.integer)) and stream >= 0:
        return int(stream)
    digest = hashlib.sha256(str(stream).encode()).digest()
    return int.from_bytes(digest[:8], "little")


def seed_sequence(root_seed: int, stream: Stream = "default") -> np.random.SeedSequence:
    """The one seed scheme: ``SeedSequence(root_seed, spawn_key=key(stream))``.

    ``stream`` is a name or a non-negative int (one spawn-key entry), or a tuple of them (one
    entry each, e.g. ``(1, epoch)``). A non-negative int is its own key; any other value
    becomes the first 8 bytes of the SHA-256 of its ``str``. Streams are independent of each
    other and of the order in which they are made.
    """
    parts = stream if isinstance(stream, tuple) else (stream,)
    return np.random.SeedSequence(int(root_seed), spawn_key=tuple(_stream_key(p) for p in parts))


def read_checkpoint(path: str | Path) -> dict:
    """The payload of a checkpoint file, read without touching the run directory.

    Returns ``{"format", "metrics_rows", "metrics_sha256", "state"}``; raises
    ``store.CorruptFile`` (naming the file and what to do) for a truncated or foreign file. A checkpoint is a pickle: load only
    your own runs' checkpoints (a shared policy reads ``policy`` files instead).
    """
    path = Path(path)
    data = path.read_bytes()
    try:
        payload = pickle.loads(data)
    except Exception as exc:  # noqa: BLE001 - a torn pickle raises many kinds of error
        raise store.CorruptFile(
            f"{path}: truncated or corrupt checkpoint ({len(data)} bytes; "
            f"{type(exc).__name__}: {exc}); "
            f"{store.recovery_advice(path)}"
        ) from exc
    if not isinstance(payload, dict) or payload.get("format") != _CHECKPOINT_FORMAT:
        raise store.CorruptFile(f"{path}: not a myomorph checkpoint; {store.recovery_advice(path)}")
    return payload


class RunContext:
    """The run's services for a learner ``fn(config: dict, run: RunContext) -> dict``.

    Attributes:
        run_dir: the run's own directory (created); the learner may write extra files here.
        seed: the run's root seed (int). Every random stream derives from it.
        run_id: the run's id (directory name).
        quick: True when the sweep runs with ``--quick`` (spec overrides already applied).
        resumed: True once ``load_checkpoint`` has returned a checkpoint.

    Resume contract: call ``load_checkpoint()`` before the first ``log_metrics``. When it
    returns a state, ``metrics.csv`` is cut back to the rows logged when that checkpoint was
    saved, so rows logged after the last checkpoint by an interrupted attempt are not
    duplicated. A ``metrics.csv`` that lost rows the checkpoint saw (deleted, truncated, torn,
    edited: checked by count and SHA-256) makes ``load_checkpoint`` return None, so the run
    is recomputed from the start; a ``metrics_damaged`` event and a warning on stderr say so. When it returns None (or a learner never calls it), the run starts afresh and
    an old ``metrics.csv`` is discarded at the first ``log_metrics``/``save_checkpoint``.
    """

    def __init__(
        self, run_dir: Path, seed: int, *, run_id: str = "", quick: bool = False, progress_every: float | None = None
    ):
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.seed = int(seed)
        self.run_id = run_id or self.run_dir.name
        self.quick = bool(quick)
        self.resumed = False
        if progress_every is None:
            progress_every = float(os.environ.get("MYOMORPH_PROGRESS_SECONDS", "10"))
        self._progress_every = progress_every
        self._metrics_path = self.run_dir / store.METRICS
        self._ckpt_path = self.run_dir / store.CHECKPOINT
        self._header: list[str] | None = None
        self._rows = 0
        self._hash = hashlib.sha256()  # of the metrics bytes written so far (header + rows)
        self._synced = False
        self._keep_rows: int | None = None  # rows to keep at sync; None = start afresh
        self._progress_start: tuple[float, int] | None = None
        self._progress_last = 0.0

    # ----------------------------------------------------------------- random streams
    def seed_sequence(self, stream: Stream = "default") -> np.random.SeedSequence:
        """A SeedSequence depending only on (root seed, stream); see ``seed_sequence``."""
        return seed_sequence(self.seed, stream)

    def rng(self, stream: Stream = "default") -> np.random.Generator:
        """A new Generator for the named stream, always starting at the same state.

        Distinct names give independent streams; the same name gives the same numbers again.
        To resume mid-stream, checkpoint ``gen.bit_generator.state`` and restore it.
        """
        return np.random.Generator(np.random.PCG64(self.seed_sequence(stream)))

    def int_seed(self, stream: Stream = "default") -> int:
        """A nonzero int seed in [1, 2**31 - 1] for libraries that take one (pycma, torch)."""
        value = int(self.seed_sequence(stream).generate_state(1, np.uint32)[0]) & 0x7FFFFFFF
        return value or 1

    # ----------------------------------------------------------------- metrics
    @property
    def metrics_rows(self) -> int:
        """Rows of ``metrics.csv`` written so far (kept ones of earlier attempts included)."""
        return self._rows

    @property
    def metrics_header(self) -> list[str] | None:
        """The columns of ``metrics.csv`` (fixed by its first row), or None before any row."""
        self._sync()
        return None if self._header is None else list(self._header)

    def _sync(self) -> None:
        """Make metrics.csv agree with the checkpoint this attempt resumes from (or none)."""
        if self._synced:
            return
        self._synced = True
        if self._keep_rows is None:
            self._metrics_path.unlink(missing_ok=True)
            return
        try:
            data = self._metrics_path.read_bytes()
        except FileNotFoundError:
            return
        lines = data.split(b"\n")[:-1]  # complete lines only; a torn last line is dropped
        if not lines:
            self._metrics_path.unlink()
            return
        kept = lines[: 1 + self._keep_rows]
        self._header = next(csv.reader([lines[0].decode()]))
        self._rows = len(kept) - 1
        new = b"\n".join(kept) + b"\n"
        self._hash = hashlib.sha256(new)
        if new != data:
            store.atomic_write_bytes(self._metrics_path, new)

    def _metrics_damage(self, payload: dict) -> tuple[int, str] | None:
        """Why ``metrics.csv`` does not hold the rows the checkpoint saw, or None."""
        expected = int(payload["metrics_rows"])
        try:
            data = self._metrics_path.read_bytes()
        except FileNotFoundError:
            return (0, "is missing") if expected else None
        kept = data.split(b"\n")[:-1][: 1 + expected]
        found = max(len(kept) - 1, 0)
        if found < expected:
            return found, f"has {found} complete rows"
        digest = payload.get("metrics_sha256")
        if digest is not None and hashlib.sha256(b"\n".join(kept) + b"\n").hexdigest() != digest:
            return found, "has rows that differ from those the checkpoint was saved with"
        return None

    def log_metrics(self, row: dict[str, Any]) -> None:
        """Append one row to ``metrics.csv`` (flushed).

        The first row fixes the columns; a later row may omit columns (written empty) but not
        add new ones. Values: int, float, bool, str (no newlines) or None; numpy scalars are
        accepted. Floats are written with full precision (``repr``).
        """
        self._sync()
        values = {}
        for key, value in row.items():
            if isinstance(value, np.generic):
                value = value.item()
            if value is not None and not isinstance(value, (bool, int, float, str)):
                raise TypeError(f"metrics column {key!r}: unsupported value {value!r}")
            if isinstance(value, str) and ("\n" in value or "\r" in value):
                raise ValueError(f"metrics column {key!r}: newline in value")
            values[str(key)] = value
        if self._header is None:
            self._header = list(values)
            self._write_line(self._header)
        else:
            extra = [k for k in values if k not in self._header]
            if extra:
                raise ValueError(
                    f"metrics columns {extra} are not in the header {self._header} (the first row fixes the columns)"
                )
        self._write_line([self._cell(values.get(k)) for k in self._header])
        self._rows += 1

    @staticmethod
    def _cell(value: Any) -> str:
        if value is None:
            return ""
        if isinstance(value, float):
            return repr(value)
        return str(value)

    def _write_line(self, fields: list[str]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(fields)
        line = buf.getvalue().encode()
        with open(self._metrics_path, "ab") as f:
            f.write(line)
        self._hash.update(line)

    # ----------------------------------------------------------------- checkpoints
    def save_checkpoint(self, obj: Any) -> None:
        """Pickle ``obj`` as the run's checkpoint (temp file + fsync + os.replace).

        Save everything a resume needs: counters, optimiser state, RNG states (including
        numpy's global RNG where a library uses it, as pycma does).
        """
        self._sync()
        if self._metrics_path.exists():  # the rows a checkpoint refers to reach the disk first
            with open(self._metrics_path, "rb") as f:
                os.fsync(f.fileno())
        payload = {
            "format": _CHECKPOINT_FORMAT,
            "metrics_rows": self._rows,
            "metrics_sha256": self._hash.hexdigest(),
            "state": obj,
        }
        store.atomic_write_bytes(self._ckpt_path, pickle.dumps(payload, pickle.HIGHEST_PROTOCOL))

    def save_phase_checkpoint(self, phase: str, obj: Any) -> None:
        """Pickle ``obj`` as the checkpoint of one phase of the run (``<phase>.ckpt.pkl``, atomic),
        beside the main checkpoint: for a learner whose later phase (MPC's closed loop) follows
        a checkpointed one. Discarded on restart; the learner checks it belongs to this run."""
        store.atomic_write_bytes(
            self.run_dir / f"{phase}{store.PHASE_CHECKPOINT_SUFFIX}", pickle.dumps(obj, pickle.HIGHEST_PROTOCOL)
        )

    def load_phase_checkpoint(self, phase: str) -> Any | None:
        """The object last given to ``save_phase_checkpoint(phase, ...)``, or None (also for a
        torn file, which a resume then recomputes)."""
        path = self.run_dir / f"{phase}{store.PHASE_CHECKPOINT_SUFFIX}"
        try:
            return pickle.loads(path.read_bytes())
        except FileNotFoundError:
            return None
        except Exception as exc:  # noqa: BLE001 - a torn pickle raises many kinds of error
            warnings.warn(
                f"{path}: unreadable phase checkpoint ({type(exc).__name__}: {exc}); recomputing the phase",
                stacklevel=2,
            )
            return None

    def load_checkpoint(self) -> Any | None:
        """The state last given to ``save_checkpoint`` (by any attempt of this run), or None."""
        try:
            payload = read_checkpoint(self._ckpt_path)
        except FileNotFoundError:
            return None
        if not self._synced:
            damage = self._metrics_damage(payload)
            if damage is not None:  # the checkpoint's rows are lost: start the run over
                found, what = damage
                expected = int(payload["metrics_rows"])
                message = (
                    f"{self._metrics_path} {what} but the checkpoint expects "
                    f"{expected}; recomputing the run from the start"
                )
                store.append_event(
                    self.run_dir,
                    "metrics_damaged",
                    action="recompute",
                    expected_rows=expected,
                    found_rows=found,
                    reason=what,
                )
                print(f"[{self.run_id}] warning: {message}", file=sys.stderr, flush=True)
                self._keep_rows = None
                self._sync()
                return None
            self._keep_rows = int(payload["metrics_rows"])
            self._sync()
        self.resumed = True
        return payload["state"]

    # ----------------------------------------------------------------- progress
    def progress(self, done: int, total: int, unit: str = "it") -> None:
        """Print a progress line (count, rate, ETA) to stderr, at most every few seconds.

        The interval is ``MYOMORPH_PROGRESS_SECONDS`` (default 10); the last step always prints.
        The rate counts only the steps done in this attempt, from the first call on: a learner
        that reports rarely (once per epoch) calls it once at its start (which prints nothing)
        so that the first report has a rate. A line without a measured rate leaves rate and ETA
        out.
        """
        now = time.monotonic()
        if self._progress_start is None:  # the clock starts at the first call
            self._progress_start = (now, done)
            self._progress_last = now
        if now - self._progress_last < self._progress_every and done < total:
            return
        self._progress_last = now
        t0, d0 = self._progress_start
        pct = 100.0 * done / total if total else 100.0
        line = f"[{self.run_id}] {done}/{total} ({pct:.0f}%)"
        if now > t0 and done > d0:
            rate = (done - d0) / (now - t0)
            line += f" {rate:.3g} {unit}/s ETA {format_duration((total - done) / rate)}"
        print(line, file=sys.stderr, flush=True)
