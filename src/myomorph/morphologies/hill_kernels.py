"""Numba kernels of the Hill muscle coupling: one physics step of muscle maths for a batch.

Shared by the env morphology (:class:`~myomorph.morphologies.hill.HillMuscle`, a batch of one)
and the batched simulator (:class:`HillBatchKernel`, driven by :mod:`myomorph.envs.hill_batch`), so both run the very same
compiled arithmetic (the batch test compares them bit for bit).

* :func:`step_kernel` advances ``(gamma, l_CE)`` of an (m, n) batch over one physics step with
  the integrator of :func:`myomorph.muscles.step` (explicit Euler or RK4 with equal substeps,
  ``l_MTC`` moving at constant velocity over the step, gamma clamped after each substep),
  stage by stage over the batch. Its point function mirrors ``myomorph.muscles.fast._point``
  operation for operation (inlined, with the ablation switches), so without ablations the
  state it computes equals ``myomorph.muscles.step(..., backend="numba")`` bit for bit
  (tested). It also returns F_MTU, the CE velocity and the activation at the start of the
  step (the observation) and the force to apply over the step (F_MTU at the start, or its
  average over the step).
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

from myomorph.muscles.fast import (
    _A_NAMES,
    _P_NAMES,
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
    _activation,
    _branch_v,
    _f_isom,
    _f_see,
    _pow,
)

ABLATE_FL = 1
ABLATE_FV = 2
ABLATE_ACT = 4

_jit = numba.njit(cache=True, fastmath=False, nogil=True)


_inline = numba.njit(cache=True, fastmath=False, nogil=True, inline="always")

# The point function (``_point``: fast._point's arithmetic with the ablations) reads the
# parameters from tuples of floats (``_row``, ``_act_row``) and calls fast's parts (``_pow``,
# ``_activation``, ``_f_isom``, ``_f_see``, ``_branch_v``), which numba compiles for tuples too.
# Passing the row ``P[j]`` instead, an array view, made numba raise and lower a reference count
# per array and call, two atomic operations that also stop the processor from overlapping
# neighbouring muscles (perf: 13 % of the batched simulation's samples in NRT_incref /
# NRT_decref). A tuple is a value, so the RK4 stages are straight code.


if len(_P_NAMES) != 21 or len(_A_NAMES) != 9:  # _row / _act_row spell the columns out
    raise ImportError("hill_kernels: the packed parameter layout of myomorph.muscles.fast changed")


@_jit
def _row(P, j):
    """Row ``j`` of the packed parameters as a tuple (a value: no reference count to keep)."""
    return (
        P[j, 0],
        P[j, 1],
        P[j, 2],
        P[j, 3],
        P[j, 4],
        P[j, 5],
        P[j, 6],
        P[j, 7],
        P[j, 8],
        P[j, 9],
        P[j, 10],
        P[j, 11],
        P[j, 12],
        P[j, 13],
        P[j, 14],
        P[j, 15],
        P[j, 16],
        P[j, 17],
        P[j, 18],
        P[j, 19],
        P[j, 20],
    )


@_jit
def _act_row(act):
    """The packed activation parameters as a tuple."""
    return (act[0], act[1], act[2], act[3], act[4], act[5], act[6], act[7], act[8])


@_inline
def _point(l_MTC, dl_MTC, gamma, l_CE, u, p, act, flags):
    """(dgamma, v, F_MTU) of one muscle (``p``: its row of ``pack_params`` as a tuple, ``act``:
    ``pack_activation`` as a tuple) with the ablations in ``flags``; with ``flags = 0`` the
    arithmetic of ``fast._point``, operation for operation."""
    uc = min(max(u, 0.0), 1.0)
    dgamma = act[_MH] * (uc - gamma)
    if flags & ABLATE_ACT:
        a = min(max(uc, act[_A0]), act[_AMAX])
    else:
        a = _activation(gamma, l_CE, p, act)
    F_max, l_opt = p[_FMAX], p[_LOPT]
    fi = 1.0 if flags & ABLATE_FL else _f_isom(l_CE, p)
    if l_CE - p[_LPEE0] > 0.0:
        fp = p[_KPEE] * _pow(l_CE - p[_LPEE0], p[_NUPEE])
    else:
        fp = 0.0
    fs = _f_see(l_MTC, l_CE, p)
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
    v = _branch_v(l_opt * B, aF, A, fs, fp, dl_MTC, -1.0, p)[0]
    if v > 0.0:
        den = p[_SE] * (aF + A)
        B = aF * (1.0 - p[_FE]) * B / den if den != 0.0 else 0.0
        A = -p[_FE] * aF
        v = _branch_v(l_opt * B, aF, A, fs, fp, dl_MTC, 1.0, p)[0]
    lB = l_opt * B
    den = lB - v
    h = lB / den if den != 0.0 else 1.0
    fce = F_max * ((aF + A) * h - A)
    rel = (1.0 - p[_RSE]) * (fce + fp) / F_max + p[_RSE]
    fsde = p[_DMAX] * rel * (dl_MTC - v)
    return dgamma, v, fs + fsde


@_inline
def _activation_of(gamma, l_CE, u, p, act, flags):
    if flags & ABLATE_ACT:
        return min(max(min(max(u, 0.0), 1.0), act[_A0]), act[_AMAX])
    return _activation(gamma, l_CE, p, act)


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

    The loops run stage by stage over all m x n muscles (one RK4 stage of every muscle, then the
    next stage), not muscle by muscle: a muscle's stages are one long chain of dependent
    divisions, square roots and ``exp``, while the muscles of one stage are independent, so the
    processor overlaps neighbouring ones. Each muscle's operations and their order are those of
    the muscle-by-muscle loop, so the numbers are the same bit for bit. Measured on the Hill
    arm's states (CPU time, one thread, benchmarks/oc_speed.py's docstring): 2.9 us per
    simulation and physics step for an (18, 6) batch, 0.68x the previous kernel's 4.2 us
    (0.75x for the env's batch of one).
    """
    m, n = W.shape[1], W.shape[2]
    h = dt / n_sub
    gmin, gmax = act[_GMIN], act[_GMAX]
    src, dst = S[cur], S[1 - cur]
    # per muscle: state (g, x), the stage slope (kg, kx), the running RK4 sums (sg, sx, sF) of
    # k1 + 2 k2 + 2 k3 + k4 (added left to right, as the one-line sum rounds) and fsum
    T = np.empty((8, m, n))
    ac = _act_row(act)
    G, X, KG, KX, SG, SX, SF, FS = T[0], T[1], T[2], T[3], T[4], T[5], T[6], T[7]
    for i in range(m):
        for j in range(n):
            g, x = src[0, i, j], src[1, i, j]
            W[5, i, j] = _activation_of(g, x, W[0, i, j], _row(P, j), ac, flags)
            G[i, j], X[i, j], FS[i, j] = g, x, 0.0
    for k in range(n_sub):
        for i in range(m):
            for j in range(n):
                l0, dl = W[1, i, j], W[2, i, j]
                lk = l0 + dl * (k * h)
                k1g, k1x, F = _point(lk, dl, G[i, j], X[i, j], W[0, i, j], _row(P, j), ac, flags)
                if k == 0:
                    W[3, i, j] = F
                    W[4, i, j] = k1x
                if method == 0:
                    G[i, j] = min(max(G[i, j] + h * k1g, gmin), gmax)
                    X[i, j] = X[i, j] + h * k1x
                    FS[i, j] += F
                else:
                    KG[i, j], KX[i, j], SG[i, j], SX[i, j], SF[i, j] = k1g, k1x, k1g, k1x, F
        if method == 0:
            continue
        for _stage in range(2):  # k2, k3: at the midpoint, from the last slope
            for i in range(m):
                for j in range(n):
                    l0, dl, g, x = W[1, i, j], W[2, i, j], G[i, j], X[i, j]
                    lm = l0 + dl * ((k + 0.5) * h)
                    kg, kx, F = _point(
                        lm, dl, g + 0.5 * h * KG[i, j], x + 0.5 * h * KX[i, j], W[0, i, j], _row(P, j), ac, flags
                    )
                    KG[i, j], KX[i, j] = kg, kx
                    SG[i, j] = SG[i, j] + 2.0 * kg
                    SX[i, j] = SX[i, j] + 2.0 * kx
                    SF[i, j] = SF[i, j] + 2.0 * F
        for i in range(m):
            for j in range(n):
                l0, dl, g, x = W[1, i, j], W[2, i, j], G[i, j], X[i, j]
                le = l0 + dl * ((k + 1.0) * h)
                k4g, k4x, F4 = _point(le, dl, g + h * KG[i, j], x + h * KX[i, j], W[0, i, j], _row(P, j), ac, flags)
                FS[i, j] += (SF[i, j] + F4) / 6.0
                g = g + h / 6.0 * (SG[i, j] + k4g)
                X[i, j] = x + h / 6.0 * (SX[i, j] + k4x)
                G[i, j] = min(max(g, gmin), gmax)
    for i in range(m):
        for j in range(n):
            dst[0, i, j] = G[i, j]
            dst[1, i, j] = X[i, j]
            W[6, i, j] = FS[i, j] / n_sub if average else W[3, i, j]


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
