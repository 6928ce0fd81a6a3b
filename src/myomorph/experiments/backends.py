"""Where runs execute: in this process, in a local process pool, or on a Ray cluster.

A backend is a context manager whose ``run(fn, tasks)`` calls ``fn(*task)`` for every task
and yields ``(task, outcome)`` pairs as they finish, in any order. ``fn`` catches the run's
own exceptions, so an exception outcome means the machinery failed: a ``WorkerDied`` when
the process computing the task died (crash, kill, out of memory) or its pool broke.
"""

from __future__ import annotations

import os
import signal
import socket
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from typing import Any, Callable, Iterator, Sequence

BACKENDS = ("serial", "process", "ray")


class WorkerDied(RuntimeError):
    """The process computing a task died, or the pool or cluster running it broke."""


class Interrupted(BaseException):
    """Raised in a pool worker on SIGTERM so that a run records the interruption."""


class SerialBackend:
    """Runs every task in this process, one after another."""

    name = "serial"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[tuple, Any]]:
        for task in tasks:
            yield task, fn(*task)


_IN_RUN = False  # pool worker: whether a task is executing


def _on_sigterm(signum, frame):
    if _IN_RUN:
        raise Interrupted("SIGTERM")  # the run records the interruption, then we exit
    os._exit(143)


def _worker_init(parent_pid: int) -> None:
    """Pool worker set-up: record SIGTERM as an interruption, exit when the driver dies."""
    signal.signal(signal.SIGTERM, _on_sigterm)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.2)
        os._exit(70)  # orphaned: the driver was killed; the run resumes on the next invocation

    threading.Thread(target=watch, name="myomorph-parent-watch", daemon=True).start()


def _call_in_worker(fn: Callable, *task: Any) -> Any:
    global _IN_RUN
    _IN_RUN = True
    try:
        return fn(*task)
    except Interrupted:
        os._exit(143)
    finally:
        _IN_RUN = False


class ProcessBackend:
    """A local ``ProcessPoolExecutor`` (spawn context) with ``workers`` processes.

    Workers exit when the driver dies (a watchdog thread), so a killed sweep leaves no
    orphan computing a run. A worker that dies breaks the whole pool: every unfinished
    task then yields ``WorkerDied``, the pool is rebuilt on the next ``run`` call.
    """

    name = "process"

    def __init__(self, workers: int | None = None):
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._shutdown(cancel=exc[0] is not None)
        return False

    def _shutdown(self, cancel: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if cancel:  # interrupted: stop the running tasks too (they record it and exit)
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
        pool.shutdown(wait=True, cancel_futures=cancel)

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[tuple, Any]]:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=min(self.workers, max(1, len(tasks))),
                mp_context=get_context("spawn"),
                initializer=_worker_init,
                initargs=(os.getpid(),),
            )
        futures = {self._pool.submit(_call_in_worker, fn, *task): task for task in tasks}
        broken = False
        while futures:
            done, _ = wait(futures, return_when=FIRST_COMPLETED)
            for fut in done:
                task = futures.pop(fut)
                try:
                    outcome = fut.result()
                except BrokenProcessPool as exc:
                    broken = True
                    outcome = WorkerDied(f"a worker process died ({exc})")
                except Exception as exc:  # e.g. an unpicklable result
                    outcome = exc
                yield task, outcome
        if broken:
            self._shutdown(cancel=True)


#: Seconds to wait for a Ray cluster's head to accept a connection before giving up.
RAY_CONNECT_TIMEOUT = 10.0


class BackendError(ValueError):
    """A backend cannot start (e.g. a Ray cluster that cannot be reached)."""


def check_reachable(address: str, timeout: float = RAY_CONNECT_TIMEOUT) -> None:
    """Fail within ``timeout`` seconds, with a message, if ``host:port`` accepts no connection.

    Ray itself retries an unreachable head for minutes; ``"auto"`` (the local cluster Ray
    finds by itself) is left to Ray.

    Raises:
        BackendError: the address is malformed or nothing answers there.
    """
    if address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        raise BackendError(f"ray: address must be host:port (or ray://host:port, or auto), got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as err:
        raise BackendError(
            f"ray: no Ray cluster answers at {address!r} within {timeout:g} s ({err}); "
            "start one with `ray start --head` or check --address"
        ) from None


class RayBackend:
    """Ray tasks (one CPU each): on the cluster at ``address``, on the already initialised
    cluster, or on a local cluster of ``workers`` CPUs started here and shut down at the end.

    Run directories must be on a file system that every node sees (the runner and the
    report read them from the driver).
    """

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None):
        self.workers, self.address = workers, address
        self._started = False

    def __enter__(self):
        import ray

        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False}
            if self.address is None:
                kwargs["num_cpus"] = self.workers or os.cpu_count()
            else:
                check_reachable(self.address)
            ray.init(address=self.address, **kwargs)
            self._started = True
        return self

    def __exit__(self, *exc):
        if self._started:
            import ray

            ray.shutdown()
            self._started = False
        return False

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[tuple, Any]]:
        import ray

        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        refs = {remote.remote(*task): task for task in tasks}
        try:
            while refs:
                done, _ = ray.wait(list(refs), num_returns=1)
                for ref in done:
                    task = refs.pop(ref)
                    try:
                        outcome = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        outcome = WorkerDied(f"{type(exc).__name__}: {exc}")
                    yield task, outcome
        finally:
            for ref in refs:  # interrupted: stop what is still queued or running
                ray.cancel(ref, force=True)


def make_backend(name: str, workers: int | None = None, address: str | None = None):
    if name == "serial":
        return SerialBackend()
    if name == "process":
        return ProcessBackend(workers)
    if name == "ray":
        return RayBackend(workers, address)
    raise ValueError(f"unknown backend {name!r} (choose from {', '.join(BACKENDS)})")
