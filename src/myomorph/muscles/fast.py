"""Numba kernels of the Hill-type MTU: the same equations as :mod:`myomorph.muscles.hill`.

The NumPy functions in :mod:`~myomorph.muscles.hill` are the reference; these compiled
loops compute the same numbers (agreement ~1e-15 relative, tested to 1e-12) without the
per-call overhead of ~60 array operations, which dominates for the small batches of the
MuJoCo coupling (e.g. 36 simulations x 6 muscles); see ``benchmarks/hill_model_speed.py``.

numba is imported when this module is imported (``myomorph.muscles`` imports it lazily,
only when a ``backend="numba"``/``"auto"`` call needs it). Kernels are compiled on first
use with ``cache=True`` (on-disk cache next to this file, or numba's user-wide cache when
that is not writable), so only the first run on a machine pays the compile time.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numba
import numpy as np

from .params import ActivationParams, HillParams, HillParamsArray

__all__ = ["derivatives", "pack_activation", "pack_params", "step_arrays"]

_DEFAULT_ACT = ActivationParams()

# Packed per-muscle row layout (columns of pack_params).
_P_NAMES = (
    "F_max",
    "l_opt",
    "dW_des",
    "dW_asc",
    "nu_des",
    "nu_asc",
    "A_rel0",
    "B_rel0",
    "S_e",
    "F_e",
    "l_PEE0",
    "nu_PEE",
    "K_PEE",
    "R_SE",
    "d_max",
    "l_SEE0",
    "l_nll",
    "nu_SEE",
    "K_nl",
    "K_l",
    "dF_SEE0",
)
(
    _FMAX,
    _LOPT,
    _DWD,
    _DWA,
    _NUD,
    _NUA,
    _AREL0,
    _BREL0,
    _SE,
    _FE,
    _LPEE0,
    _NUPEE,
    _KPEE,
    _RSE,
    _DMAX,
    _LSEE0,
    _LNLL,
    _NUSEE,
    _KNL,
    _KL,
    _DFSEE0,
) = range(len(_P_NAMES))

_A_NAMES = ("M_H", "nu", "a0", "rho_opt", "k", "full_hatze", "gamma_min", "gamma_max", "a_max")
_MH, _NU, _A0, _RHO, _K, _FULL, _GMIN, _GMAX, _AMAX = range(len(_A_NAMES))


# Packed arrays per parameter object, keyed by id() and checked through a weak reference
# (the parameter objects are frozen, so a packed array stays valid for the object's life).
_CACHE: dict[int, tuple[weakref.ref, np.ndarray]] = {}


def _cached(obj: Any, build) -> np.ndarray:
    hit = _CACHE.get(id(obj))
    if hit is not None and hit[0]() is obj:
        return hit[1]
    arr = build(obj)
    arr.setflags(write=False)
    key = id(obj)
    _CACHE[key] = (weakref.ref(obj, lambda _r, k=key: _CACHE.pop(k, None)), arr)
    return arr


def _build_params(params: HillParams | HillParamsArray) -> np.ndarray:
    cols = [np.atleast_1d(np.asarray(getattr(params, k), dtype=np.float64)) for k in _P_NAMES]
    return np.ascontiguousarray(np.stack(cols, axis=-1))


def _build_activation(act: ActivationParams) -> np.ndarray:
    return np.array([float(getattr(act, k)) for k in _A_NAMES], dtype=np.float64)


def pack_params(params: HillParams | HillParamsArray) -> np.ndarray:
    """Packed parameters with derived constants: read-only C-contiguous (n_muscles, 21) array.

    Cached per parameter object (they are immutable).
    """
    return _cached(params, _build_params)


def pack_activation(act: ActivationParams) -> np.ndarray:
    """Packed activation parameters: read-only float64 array of length 9 (cached)."""
    return _cached(act, _build_activation)


_jit = numba.njit(cache=True, fastmath=False, nogil=True)
# Inlined into their callers by numba itself: left to LLVM, these two stayed calls, and each
# call stored the 21 muscle parameters (a tuple, in hill_kernels) and the caller's live values
# on the stack (0.72-0.78x the batched Hill kernel's time inlined; the same arithmetic).
_inline = numba.njit(cache=True, fastmath=False, nogil=True, inline="always")


@_jit
def _pow(x: float, e: float) -> float:
    """x**e for x >= 0, with the exponents of the standard sets done by multiplication and
    sqrt (about 3x faster than pow, equal to within an ulp or two)."""
    if e == 3.0:
        return x * x * x
    if e == 2.5:
        return x * x * math.sqrt(x)
    if e == 1.5:
        return x * math.sqrt(x)
    if e == 2.0:
        return x * x
    return x**e


@_jit
def _f_isom(l_CE: float, p: np.ndarray) -> float:
    if l_CE >= p[_LOPT]:
        dW, nu = p[_DWD], p[_NUD]
    else:
        dW, nu = p[_DWA], p[_NUA]
    return math.exp(-_pow(abs((l_CE / p[_LOPT] - 1.0) / dW), nu))


@_jit
def _f_see(l_MTC: float, l_CE: float, p: np.ndarray) -> float:
    l_SEE = abs(l_MTC - l_CE)
    if l_SEE <= p[_LSEE0]:
        return 0.0
    if l_SEE < p[_LNLL]:
        return p[_KNL] * _pow(l_SEE - p[_LSEE0], p[_NUSEE])
    return p[_DFSEE0] + p[_KL] * (l_SEE - p[_LNLL])


@_inline
def _branch_v(lB: float, aF: float, A: float, fs: float, fp: float, dl: float, s: float, p: np.ndarray):
    F_max, d_max, R_SE = p[_FMAX], p[_DMAX], p[_RSE]
    fpee_rel = fp / F_max
    D0 = lB * d_max * (R_SE + (1.0 - R_SE) * (aF + fpee_rel))
    C2 = d_max * (R_SE - (A - fpee_rel) * (1.0 - R_SE))
    C1 = -C2 * dl - D0 - fs + fp - F_max * A
    C0 = D0 * dl + lB * (fs - fp - F_max * aF)
    disc = C1 * C1 - 4.0 * C2 * C0
    if not disc >= 0.0:
        return 0.0, False
    sq = math.sqrt(disc)
    if s * C1 > 0.0:
        return 2.0 * C0 / (-C1 - s * sq), True
    if C2 != 0.0:
        return (-C1 + s * sq) / (2.0 * C2), True
    if C1 != 0.0:
        return -C0 / C1, True
    return 0.0, True


@_inline
def _activation(gamma: float, l_CE: float, p: np.ndarray, act: np.ndarray) -> float:
    g = min(max(gamma, act[_GMIN]), act[_GMAX])
    l_rel = max(l_CE / p[_LOPT], 0.0)
    if act[_FULL] != 0.0:
        l_rel = min(l_rel, act[_K] * (1.0 - 1e-9))
        rho = act[_RHO] * (act[_K] - 1.0) / (act[_K] - l_rel) * l_rel
    else:
        rho = act[_RHO] * l_rel
    w = _pow(g * rho, act[_NU])
    a = 1.0 - (1.0 - act[_A0]) / (1.0 + w)
    return min(max(a, act[_A0]), act[_AMAX])


@_jit
def _point(l_MTC: float, dl_MTC: float, gamma: float, l_CE: float, u: float, p: np.ndarray, act: np.ndarray):
    """(dgamma, v, F_MTU) for one muscle; mirrors hill.derivatives."""
    uc = min(max(u, 0.0), 1.0)
    dgamma = act[_MH] * (uc - gamma)
    a = _activation(gamma, l_CE, p, act)
    F_max, l_opt = p[_FMAX], p[_LOPT]
    fi = _f_isom(l_CE, p)
    if l_CE - p[_LPEE0] > 0.0:
        fp = p[_KPEE] * _pow(l_CE - p[_LPEE0], p[_NUPEE])
    else:
        fp = 0.0
    fs = _f_see(l_MTC, l_CE, p)
    aF = a * fi
    L_A = 1.0 if l_CE < l_opt else fi
    A = p[_AREL0] * L_A * (1.0 + 3.0 * a) / 4.0
    B = p[_BREL0] * (3.0 + 4.0 * a) / 7.0
    v, ok = _branch_v(l_opt * B, aF, A, fs, fp, dl_MTC, -1.0, p)
    if v > 0.0:
        den = p[_SE] * (aF + A)
        B = aF * (1.0 - p[_FE]) * B / den if den != 0.0 else 0.0
        A = -p[_FE] * aF
        v, ok = _branch_v(l_opt * B, aF, A, fs, fp, dl_MTC, 1.0, p)
    lB = l_opt * B
    den = lB - v
    h = lB / den if den != 0.0 else 1.0
    fce = F_max * ((aF + A) * h - A)
    rel = (1.0 - p[_RSE]) * (fce + fp) / F_max + p[_RSE]
    fsde = p[_DMAX] * rel * (dl_MTC - v)
    return dgamma, v, fs + fsde


@_jit
def _derivs_kernel(L, DL, G, LCE, U, P, act, out_dg, out_v, out_F):
    m, n = L.shape
    np_ = P.shape[0]
    for i in range(m):
        for j in range(n):
            row = P[j] if np_ > 1 else P[0]
            dg, v, F = _point(L[i, j], DL[i, j], G[i, j], LCE[i, j], U[i, j], row, act)
            out_dg[i, j] = dg
            out_v[i, j] = v
            out_F[i, j] = F


@_jit
def _step_kernel(G, LCE, L, DL, U, dt, n_sub, method, P, act, out_G, out_LCE, out_F):
    """method 0 = explicit Euler, 1 = classical RK4; l_MTC(t + tau) = L + DL tau."""
    m, n = L.shape
    np_ = P.shape[0]
    h = dt / n_sub
    gmin, gmax = act[_GMIN], act[_GMAX]
    for i in range(m):
        for j in range(n):
            p = P[j] if np_ > 1 else P[0]
            l0, dl, u = L[i, j], DL[i, j], U[i, j]
            g, x = G[i, j], LCE[i, j]
            F0 = 0.0
            for k in range(n_sub):
                lk = l0 + dl * (k * h)
                k1g, k1x, F = _point(lk, dl, g, x, u, p, act)
                if k == 0:
                    F0 = F
                if method == 0:
                    g = g + h * k1g
                    x = x + h * k1x
                else:
                    lm = l0 + dl * ((k + 0.5) * h)
                    le = l0 + dl * ((k + 1.0) * h)
                    k2g, k2x, _ = _point(lm, dl, g + 0.5 * h * k1g, x + 0.5 * h * k1x, u, p, act)
                    k3g, k3x, _ = _point(lm, dl, g + 0.5 * h * k2g, x + 0.5 * h * k2x, u, p, act)
                    k4g, k4x, _ = _point(le, dl, g + h * k3g, x + h * k3x, u, p, act)
                    g = g + h / 6.0 * (k1g + 2.0 * k2g + 2.0 * k3g + k4g)
                    x = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
                g = min(max(g, gmin), gmax)
            out_G[i, j] = g
            out_LCE[i, j] = x
            out_F[i, j] = F0


def _prep(arrays: tuple[Any, ...], params: HillParams | HillParamsArray) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast inputs to one shape and view them as C-contiguous (m, n) float64 arrays."""
    shape = np.broadcast_shapes(*(np.shape(x) for x in arrays), np.shape(params.F_max))
    n = shape[-1] if shape else 1
    out = []
    for x in arrays:
        x = np.asarray(x, dtype=np.float64)
        if x.shape != shape or not x.flags.c_contiguous:
            x = np.ascontiguousarray(np.broadcast_to(x, shape))
        out.append(x.reshape(-1, n))
    return shape, out


def derivatives(l_MTC, dl_MTC, gamma, l_CE, u, params, act_params=None, packed=None):
    """Compiled :func:`myomorph.muscles.hill.derivatives` (same arguments and results).

    Args:
        packed: Optional result of :func:`pack_params` for ``params`` (saves repacking).
    """
    act = pack_activation(_DEFAULT_ACT if act_params is None else act_params)
    P = pack_params(params) if packed is None else packed
    shape, (L, DL, G, LCE, U) = _prep((l_MTC, dl_MTC, gamma, l_CE, u), params)
    dg = np.empty(L.shape)
    v = np.empty(L.shape)
    F = np.empty(L.shape)
    _derivs_kernel(L, DL, G, LCE, U, P, act, dg, v, F)
    return dg.reshape(shape), v.reshape(shape), F.reshape(shape)


def step_arrays(gamma, l_CE, l_MTC, dl_MTC, u, dt, n_substeps, method, params, act_params, packed=None):
    """Compiled integrator core used by :func:`myomorph.muscles.integrate.step`.

    Returns ``(gamma_new, l_CE_new, F_MTU_start)`` of the broadcast shape.
    """
    act = pack_activation(act_params)
    P = pack_params(params) if packed is None else packed
    shape, (G, LCE, L, DL, U) = _prep((gamma, l_CE, l_MTC, dl_MTC, u), params)
    code = {"euler": 0, "rk4": 1}[method]
    og = np.empty(L.shape)
    ox = np.empty(L.shape)
    oF = np.empty(L.shape)
    _step_kernel(G, LCE, L, DL, U, float(dt), int(n_substeps), code, P, act, og, ox, oF)
    return og.reshape(shape), ox.reshape(shape), oF.reshape(shape)
