"""Several runner processes over one output root: ``myomorph reproduce --queues N``.

``reproduce --workers N`` runs the specs one after another, each with a pool of N: at the end of
each spec, workers wait for its last runs (an RL run can take an hour) before the next spec
starts. ``--queues N`` starts N processes instead, each running every spec in the same order
with one worker. A process takes the next run that no other one holds: run directories are
locked while computed (:class:`~myomorph.rundir.store.RunLock`), a locked run is passed over as
``running``, and a run that another sweep has finished meanwhile is adopted
(:mod:`myomorph.experiments.reuse`, under the same lock). So the cores stay busy across spec
boundaries, and each run is computed once. A queue that finds nothing left to compute exits;
the caller then reports once. Stopping (Ctrl-C, SIGTERM) stops every queue; the runs resume
from their checkpoints the next time.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path


class QueueError(RuntimeError):
    """A queue process ended with an error (its runs' own failures are recorded in their run
    directories and do not end a queue)."""


def queue_command(out: Path, budget: str, specs: list[str], reuse: bool = True) -> list[str]:
    """The command line of one queue: ``reproduce --compute-only`` with one worker."""
    cmd = [sys.executable, "-m", "myomorph.experiments", "reproduce", "--compute-only", "--workers", "1"]
    cmd += ["--budget", budget, "--out", str(out), "--specs", *specs]
    return cmd + ([] if reuse else ["--no-reuse"])


def honour_interrupts() -> None:
    """Make Ctrl-C (SIGINT) stop this process even when it was started in the background.

    A non-interactive shell starts ``cmd &`` with SIGINT ignored, the process inherits that,
    and Python then installs no KeyboardInterrupt handler: ``kill -INT`` would do nothing, and
    neither would the SIGINT with which :func:`run_queues` stops its queues (it then killed
    them after a minute, without their runs recording the interruption). The CLI entry points
    call this first."""
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _relay(stream, prefix: str, log: Callable[[str], None]) -> None:
    for line in stream:
        log(prefix + line.rstrip("\n"))


def run_queues(
    out: Path, budget: str, specs: list[str], queues: int, *, reuse: bool = True, log: Callable[[str], None]
) -> None:
    """Compute ``specs`` at ``budget`` into ``out`` with ``queues`` processes side by side
    (module docstring); their lines go to ``log``, prefixed ``[queue i]``.

    Raises:
        ValueError: on fewer than 2 queues.
        QueueError: when a queue process ended with a non-zero status (after all have ended).
    """
    if isinstance(queues, bool) or not isinstance(queues, int) or queues < 2:
        raise ValueError(f"queues must be an int of at least 2, got {queues!r}")
    cmd = queue_command(out, budget, specs, reuse)
    procs: list[subprocess.Popen] = []
    relays: list[threading.Thread] = []
    previous = None
    if threading.current_thread() is threading.main_thread():  # SIGTERM to this process stops the queues too
        previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        for i in range(queues):
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
            relay = threading.Thread(target=_relay, args=(proc.stdout, f"[queue {i + 1}] ", log), daemon=True)
            relay.start()
            procs.append(proc)
            relays.append(relay)
        codes = [proc.wait() for proc in procs]
    except BaseException:  # Ctrl-C or SIGTERM here: stop every queue, they resume next time
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs:
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    for relay in relays:
        relay.join()
    failed = [(i + 1, code) for i, code in enumerate(codes) if code != 0]
    if failed:
        raise QueueError(", ".join(f"queue {i} exited with status {code}" for i, code in failed))


__all__ = ["QueueError", "honour_interrupts", "queue_command", "run_queues"]
