"""Numba kernels of the Hill muscle coupling: one physics step of muscle maths for a batch.

Shared by the env morphology (:class:`~myomorph.morphologies.hill.HillMuscle`, a batch of one)
and the batched simulator (:class:`HillBatchKernel`, driven by :mod:`myomorph.envs.hill_batch`), so both run the very same
compiled arithmetic (the batch test compares them bit for bit).

* :func:`step_kernel` advances ``(gamma, l_CE)`` of an (m, n) batch over one physics step with
  the integrator of :func:`myomorph.muscles.step` (explicit Euler or RK4 with equal substeps,
  ``l_MTC`` moving at constant velocity over the step, gamma clamped after each substep). Its
  point function mirrors ``myomorph.muscles.fast._point`` operation for operation (inlined,
  with the ablation switches), so without ablations the state it computes equals
  ``myomorph.muscles.step(..., backend="numba")`` bit for bit (tested). It also returns
  F_MTU, the CE velocity and the activation at the start of the step (the observation) and
  the force to apply over the step (F_MTU at the start, or its average over the step).
* Ablations (bit flags, paper Suppl. G / Fig. 11): :data:`ABLATE_FL` (F_isom = 1, so also
  L_A = 1 on the descending limb), :data:`ABLATE_FV` (F_CE = F_max a F_isom for every v; v then
  follows from the force balance, which is linear in v: the SDE alone carries the velocity,
  ``v = dl_MTC - (F_CE + F_PEE - F_SEE) / d_SDE``), :data:`ABLATE_ACT` (a = u clipped to
  [a0, a_max]; gamma is still integrated but does not enter the force).
* :func:`tendon_step` / :func:`lever_step` gather l_MTC, dl_MTC from MuJoCo's arrays of each
  simulation (typed lists of views into MjData, which never move), run :func:`step_kernel`,
  and scatter ``ctrl = -F`` (tendon actuators) or ``ctrl = -R0^T F`` (joint motors, constant
  lever arms) back: one compiled call per physics step for the whole batch.
* :func:`new_warnings`: MuJoCo's divergence-warning counters of each simulation, compiled.
"""

from __future__ import annotations

import numba
import numpy as np

from myomorph.muscles import fast
from myomorph.muscles.fast import (
    _A0,
    _AMAX,
    _AREL0,
    _BREL0,
    _DMAX,
    _FE,
    _FMAX,
    _GMAX,
    _GMIN,
    _KPEE,
    _LOPT,
    _LPEE0,
    _MH,
    _NUPEE,
    _RSE,
    _SE,
)

ABLATE_FL = 1
ABLATE_FV = 2
ABLATE_ACT = 4

_jit = numba.njit(cache=True, fastmath=False, nogil=True)


@numba.njit(cache=True, fastmath=False, nogil=True, inline="always")
def _point_ablated(l_MTC, dl_MTC, gamma, l_CE, u, p, act, flags):
    """(dgamma, v, F_MTU) of one muscle with the ablations in ``flags``; with ``flags = 0`` the
    arithmetic of ``fast._point``, operation for operation (inlined: ~30 % faster than calling it)."""
    uc = min(max(u, 0.0), 1.0)
    dgamma = act[_MH] * (uc - gamma)
    if flags & ABLATE_ACT:
        a = min(max(uc, act[_A0]), act[_AMAX])
    else:
        a = fast._activation(gamma, l_CE, p, act)
    F_max, l_opt = p[_FMAX], p[_LOPT]
    fi = 1.0 if flags & ABLATE_FL else fast._f_isom(l_CE, p)
    if l_CE - p[_LPEE0] > 0.0:
        fp = p[_KPEE] * fast._pow(l_CE - p[_LPEE0], p[_NUPEE])
    else:
        fp = 0.0
    fs = fast._f_see(l_MTC, l_CE, p)
    aF = a * fi
    if flags & ABLATE_FV:
        fce = F_max * aF
        rel = (1.0 - p[_RSE]) * (fce + fp) / F_max + p[_RSE]
        d = p[_DMAX] * rel
        v = dl_MTC - (fce + fp - fs) / d if d > 0.0 else dl_MTC
        return dgamma, v, fs + d * (dl_MTC - v)
    L_A = 1.0 if l_CE < l_opt else fi
    A = p[_AREL0] * L_A * (1.0 + 3.0 * a) / 4.0
    B = p[_BREL0] * (3.0 + 4.0 * a) / 7.0
    v, ok = fast._branch_v(l_opt * B, aF, A, fs, fp, dl_MTC, -1.0, p)
    if v > 0.0:
        den = p[_SE] * (aF + A)
        B = aF * (1.0 - p[_FE]) * B / den if den != 0.0 else 0.0
        A = -p[_FE] * aF
        v, ok = fast._branch_v(l_opt * B, aF, A, fs, fp, dl_MTC, 1.0, p)
    lB = l_opt * B
    den = lB - v
    h = lB / den if den != 0.0 else 1.0
    fce = F_max * ((aF + A) * h - A)
    rel = (1.0 - p[_RSE]) * (fce + fp) / F_max + p[_RSE]
    fsde = p[_DMAX] * rel * (dl_MTC - v)
    return dgamma, v, fs + fsde


@numba.njit(cache=True, fastmath=False, nogil=True, inline="always")
def _point(l_MTC, dl_MTC, gamma, l_CE, u, p, act, flags):
    return _point_ablated(l_MTC, dl_MTC, gamma, l_CE, u, p, act, flags)


@_jit
def _activation_of(gamma, l_CE, u, p, act, flags):
    if flags & ABLATE_ACT:
        return min(max(min(max(u, 0.0), 1.0), act[_A0]), act[_AMAX])
    return fast._activation(gamma, l_CE, p, act)


@_jit
def step_kernel(S, W, cur, dt, n_sub, method, flags, average, P, act):
    """Advance (gamma, l_CE) of an (m, n) batch by ``dt``; method 0 = Euler, 1 = RK4.

    ``S``: (2, 2, m, n) muscle state in two buffers; reads ``S[cur]``, writes ``S[1 - cur]``
    (``[., 0]`` gamma, ``[., 1]`` l_CE). ``W``: (7, m, n) work rows: 0 u, 1 l_MTC, 2 dl_MTC (in);
    3 F_MTU, 4 v, 5 a at the start of the step, 6 the force to apply (out): F_MTU at the start
    (``average = 0``) or its average over the step (``average = 1``: the RK4 quadrature
    ``(F1 + 2 F2 + 2 F3 + F4) / 6`` of the stage forces, the mean of the substep-start forces
    for Euler). The state arithmetic is that of ``myomorph.muscles.fast._step_kernel``,
    operation for operation.
    """
    m, n = W.shape[1], W.shape[2]
    h = dt / n_sub
    gmin, gmax = act[_GMIN], act[_GMAX]
    src, dst = S[cur], S[1 - cur]
    for i in range(m):
        for j in range(n):
            p = P[j]
            u, l0, dl = W[0, i, j], W[1, i, j], W[2, i, j]
            g, x = src[0, i, j], src[1, i, j]
            W[5, i, j] = _activation_of(g, x, u, p, act, flags)
            fsum = 0.0
            for k in range(n_sub):
                lk = l0 + dl * (k * h)
                k1g, k1x, F = _point(lk, dl, g, x, u, p, act, flags)
                if k == 0:
                    W[3, i, j] = F
                    W[4, i, j] = k1x
                if method == 0:
                    g = g + h * k1g
                    x = x + h * k1x
                    fsum += F
                else:
                    lm = l0 + dl * ((k + 0.5) * h)
                    le = l0 + dl * ((k + 1.0) * h)
                    k2g, k2x, F2 = _point(lm, dl, g + 0.5 * h * k1g, x + 0.5 * h * k1x, u, p, act, flags)
                    k3g, k3x, F3 = _point(lm, dl, g + 0.5 * h * k2g, x + 0.5 * h * k2x, u, p, act, flags)
                    k4g, k4x, F4 = _point(le, dl, g + h * k3g, x + h * k3x, u, p, act, flags)
                    fsum += (F + 2.0 * F2 + 2.0 * F3 + F4) / 6.0
                    g = g + h / 6.0 * (k1g + 2.0 * k2g + 2.0 * k3g + k4g)
                    x = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
                g = min(max(g, gmin), gmax)
            dst[0, i, j] = g
            dst[1, i, j] = x
            W[6, i, j] = fsum / n_sub if average else W[3, i, j]


@_jit
def tendon_step(Ls, DLs, ctrls, tid, aid, S, W, cur, dt, n_sub, method, flags, average, P, act):
    """Gather ``ten_length``/``ten_velocity`` of each simulation, step, write ``ctrl = -F``."""
    m, n = W.shape[1], W.shape[2]
    for i in range(m):
        lb, dlb = Ls[i], DLs[i]
        for j in range(n):
            W[1, i, j] = lb[tid[j]]
            W[2, i, j] = dlb[tid[j]]
    step_kernel(S, W, cur, dt, n_sub, method, flags, average, P, act)
    for i in range(m):
        c = ctrls[i]
        for j in range(n):
            c[aid[j]] = -W[6, i, j]


@_jit
def lever_step(Qs, QVs, ctrls, qadr, dadr, aid, R0, l0, q0, S, W, cur, dt, n_sub, method, flags, average, P, act):
    """Constant lever arms (R0: (m, n, joints)): ``l_MTC = l0 + R0 (q - q0)``, ``dl_MTC = R0 dq``;
    step; joint motors ``ctrl = -R0^T F``."""
    m, n = W.shape[1], W.shape[2]
    nj = qadr.shape[0]
    for i in range(m):
        q, qv = Qs[i], QVs[i]
        for j in range(n):
            s = l0[i, j]
            ds = 0.0
            for k in range(nj):
                s += R0[i, j, k] * (q[qadr[k]] - q0[i, k])
                ds += R0[i, j, k] * qv[dadr[k]]
            W[1, i, j] = s
            W[2, i, j] = ds
    step_kernel(S, W, cur, dt, n_sub, method, flags, average, P, act)
    for i in range(m):
        c = ctrls[i]
        for k in range(nj):
            tau = 0.0
            for j in range(n):
                tau -= R0[i, j, k] * W[6, i, j]
            c[aid[k]] = tau


@_jit
def new_warnings(numbers, ids, totals, alive):
    """Mark simulations whose MuJoCo divergence-warning count grew (``alive[i] = False``).

    Returns the number of simulations newly marked.
    """
    fresh = 0
    for i in range(len(numbers)):
        if not alive[i]:
            continue
        s = 0
        w = numbers[i]
        for k in ids:
            s += w[k]
        if s != totals[i]:
            alive[i] = False
            fresh += 1
    return fresh


def typed_views(arrays) -> numba.typed.List:
    """A numba typed list of 1-D float64 (or int32) views, e.g. ``[d.ten_length for d in datas]``."""
    out = numba.typed.List()
    for a in arrays:
        out.append(a)
    return out


class HillBatchKernel:
    """The Hill muscle's batch kernel (:class:`~myomorph.morphologies.base.BatchKernel`): the
    muscle state of P simulations, one compiled call per physics step for all of them.

    Built by ``HillMuscle.batch_kernel(datas)`` right after the env was reset (or set to a
    state): every simulation starts from the morphology's current muscle state.

    Args:
        morph: the bound :class:`~myomorph.morphologies.hill.HillMuscle` of the env.
        datas: one ``MjData`` per simulation (copies of the env's data).
    """

    def __init__(self, morph, datas) -> None:
        pop, n = len(datas), len(morph.muscle_names)
        c0 = morph._cur
        self._S = np.empty((2, 2, pop, n))
        self._S[0] = morph._S[c0, :, 0][:, None, :]
        self._W = np.empty((7, pop, n))
        self._W[:] = morph._W[:, 0][:, None, :]
        self._cur = 0
        self._morph = morph
        self._ctrls = typed_views([d.ctrl for d in datas])
        self._lever = morph.constant_lever_arms
        if self._lever:
            self._Qs, self._QVs = typed_views([d.qpos for d in datas]), typed_views([d.qvel for d in datas])
            self._R0 = np.ascontiguousarray(np.broadcast_to(morph._R0, (pop, *morph._R0.shape[1:])))
            self._l0 = np.ascontiguousarray(np.broadcast_to(morph._l0, (pop, n)))
            self._q0 = np.ascontiguousarray(np.broadcast_to(morph._q0, (pop, morph._q0.shape[1])))
        else:
            self._Ls, self._DLs = (
                typed_views([d.ten_length for d in datas]),
                typed_views([d.ten_velocity for d in datas]),
            )
        self._cfg = (
            morph._dt,
            morph.n_substeps,
            morph._method,
            morph.flags,
            morph.coupling == "average",
            morph._P,
            morph._act,
        )

    def set_controls(self, controls: np.ndarray) -> None:
        """Stimulations (P, n) held from now on."""
        self._W[0] = controls

    def forces(self) -> None:
        """Each simulation's ``ctrl`` for its current state (after MuJoCo's position and
        velocity stages), and the muscle state at the end of the coming physics step."""
        m, S, W, c = self._morph, self._S, self._W, self._cur
        if self._lever:
            lever_step(
                self._Qs,
                self._QVs,
                self._ctrls,
                m._qadr,
                m._dadr,
                m._aid,
                self._R0,
                self._l0,
                self._q0,
                S,
                W,
                c,
                *self._cfg,
            )
        else:
            tendon_step(self._Ls, self._DLs, self._ctrls, m._tid, m._aid, S, W, c, *self._cfg)

    def advance(self) -> None:
        """The physics step was taken: its end state becomes the current one."""
        self._cur = 1 - self._cur

    def tendon_step_args(self) -> tuple | None:
        """The arguments of :func:`tendon_step` after ``S, W``, less ``cur`` (for a compiled
        caller that steps the batch itself: ``myomorph.envs.hill_batch``), or None for constant
        lever arms."""
        if self._lever:
            return None
        m = self._morph
        return (self._Ls, self._DLs, self._ctrls, m._tid, m._aid, self._S, self._W, *self._cfg)

    def outputs(self) -> dict[str, np.ndarray]:
        """F_MTU and activation (P, n) at the current state (views: copy to keep)."""
        return {"force": self._W[3], "activation": self._W[5]}


__all__ = [
    "ABLATE_ACT",
    "ABLATE_FL",
    "ABLATE_FV",
    "HillBatchKernel",
    "lever_step",
    "new_warnings",
    "step_kernel",
    "tendon_step",
    "typed_views",
]
