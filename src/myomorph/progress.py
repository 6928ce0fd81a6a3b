"""Shared helpers for progress lines."""

from __future__ import annotations

import math
import sys
import time


def format_duration(seconds: float) -> str:
    """Seconds as ``h:mm:ss`` (``?`` when unknown or infinite)."""
    if not math.isfinite(seconds):
        return "?"
    hours, rest = divmod(int(round(seconds)), 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}"


def generation_progress(label: str, generations: int, stream=None):
    """A CMA-ES ``callback(state, row)`` that prints one line per generation to ``stream``
    (default stderr): ``label: generation g/G, best cost, rate, ETA``."""
    start = time.perf_counter()

    def callback(state, row) -> None:
        done = int(state.generation)
        elapsed = time.perf_counter() - start
        eta = elapsed / done * (generations - done) if done else float("inf")
        print(
            f"{label}: generation {done}/{generations}, best cost {state.best_cost:.6g}, "
            f"{done / max(elapsed, 1e-9) * 60:.3g} gen/min, ETA {format_duration(eta)}",
            file=stream or sys.stderr,
            flush=True,
        )

    return callback
