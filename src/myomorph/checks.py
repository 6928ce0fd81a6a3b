"""Argument checks that name the parameter: every constructor validates its input with these,
so a mistake fails at construction with ``owner: key ...`` instead of a NumPy message later."""

from __future__ import annotations

import math
from numbers import Real

import numpy as np


def number(owner: str, key: str, value, *, minimum: float | None = None, positive: bool = False) -> float:
    """A finite real number (bools and strings are rejected), optionally ``>= minimum`` or ``> 0``.

    Raises:
        ValueError: naming ``owner`` and ``key``.
    """
    if isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
        raise ValueError(f"{owner}: {key} must be a real number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{owner}: {key} must be finite, got {value!r}")
    if positive and not out > 0:
        raise ValueError(f"{owner}: {key} must be positive, got {value!r}")
    if minimum is not None and out < minimum:
        raise ValueError(f"{owner}: {key} must be >= {minimum}, got {value!r}")
    return out


def numbers(owner: str, key: str, value, n: int | None = None) -> np.ndarray:
    """A scalar or sequence of finite real numbers as a float array; with ``n``, a scalar is
    broadcast to ``n`` values and a sequence must have exactly ``n``.

    Raises:
        ValueError: naming ``owner`` and ``key`` (wrong type, shape, or a non-finite value).
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        arr = np.asarray([None])
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"{owner}: {key} must be a number or a sequence of numbers, got {value!r}")
    arr = arr.astype(float)
    if n is not None:
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        elif arr.shape != (n,):
            raise ValueError(f"{owner}: {key} needs 1 or {n} values (one per joint), got {value!r}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{owner}: {key} must be finite, got {value!r}")
    return arr
