"""MuJoCo's C library as the ``mujoco`` bindings loaded it, and its profiling timers.

:func:`mujoco_library`: a ``ctypes`` handle of the very ``libmujoco`` the bindings loaded (opened
with ``RTLD_NOLOAD``: never a second copy), for code that calls MuJoCo's C functions directly
(the Hill arm's compiled batch loop, :mod:`myomorph.envs.hill_batch`).

:func:`timers_off`: MuJoCo times the stages of every ``mj_step`` / ``mj_forward`` into
``MjData.timer`` through the global callback ``mjcb_time``. The bindings of MuJoCo 4 set it to a
clock of their own (``mujoco.get_mjcb_time()`` still answers None), so each physics step makes
dozens of ``clock_gettime`` calls: 12 % of the Hill arm's batched rollouts and 16 % of the
torque arm's ``mujoco.rollout`` (CPU time, one thread, benchmarks/oc_speed.py's docstring). The
timers only fill ``MjData.timer``, which no physics reads, so turning them off changes no
number; the batch simulators do so while they run and restore the callback after.
"""

from __future__ import annotations

import ctypes
import glob
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import mujoco

__all__ = ["mujoco_library", "timers_off"]

_library_cache: list = []
_lock = threading.Lock()
_timers = {"depth": 0, "saved": None}


def mujoco_library() -> ctypes.CDLL | None:
    """The ``libmujoco`` that the ``mujoco`` bindings loaded, or None when it cannot be found."""
    if not _library_cache:
        found = None
        folder = os.path.dirname(mujoco.__file__)
        paths = sorted(
            glob.glob(os.path.join(folder, "libmujoco.so*")) + glob.glob(os.path.join(folder, "libmujoco*.dylib"))
        )
        for path in paths:
            try:
                found = ctypes.CDLL(path, mode=getattr(os, "RTLD_NOLOAD", 0) | ctypes.RTLD_LOCAL)
                break
            except OSError:
                continue
        _library_cache.append(found)
    return _library_cache[0]


def _time_callback() -> ctypes.c_void_p | None:
    lib = mujoco_library()
    if lib is None:
        return None
    try:
        return ctypes.c_void_p.in_dll(lib, "mjcb_time")
    except ValueError:  # no such symbol
        return None


@contextmanager
def timers_off() -> Iterator[None]:
    """MuJoCo's profiling timers (``mjcb_time``, the source of ``MjData.timer``) off inside the
    block, for every thread of the process; the callback is restored when the outermost such
    block (of any thread) ends. Nothing physical changes. A callback set with
    ``mujoco.set_mjcb_time`` inside such a block is replaced by the saved one at its end."""
    callback = _time_callback()
    if callback is None:
        yield
        return
    with _lock:
        if _timers["depth"] == 0:
            _timers["saved"] = callback.value
            callback.value = None
        _timers["depth"] += 1
    try:
        yield
    finally:
        with _lock:
            _timers["depth"] -= 1
            if _timers["depth"] == 0:
                callback.value = _timers["saved"]
                _timers["saved"] = None
