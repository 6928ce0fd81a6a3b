"""Hill-type muscle-tendon unit of Haeufle et al. (2014), NumPy reference implementation.

Elements: contractile element (CE), parallel elastic element (PEE), serial elastic element
(SEE) and serial damping element (SDE); Hatze activation dynamics as simplified by Rockenfeller
et al. (2015). Equations: REFERENCE.md section 3 (from the authors' ``mtc_model_matlab.m``).

Every function is pure and vectorised: inputs broadcast against each other and against the
parameter arrays, so with a :class:`~myomorph.muscles.params.HillParamsArray` of ``n``
muscles the inputs have shape ``(batch..., n)``; with a single
:class:`~myomorph.muscles.params.HillParams` any shape works. SI units throughout
(m, m/s, N, s). ``v`` is the CE velocity ``dl_CE/dt`` (negative when shortening).

Guards (no NaN for finite inputs):

* Negative discriminant of the velocity quadratic: ``v = 0`` (as in ``mtc_model_matlab.m``);
  the element is flagged ``guarded`` and the force balance does not hold for it.
* The root is evaluated in the cancellation-free form: the wanted root
  ``(-C1 + s sqrt(D)) / (2 C2)`` (``s = -1`` concentric, ``+1`` eccentric) equals
  ``2 C0 / (-C1 - s sqrt(D))``; the second form is used when ``s C1 > 0``. It needs no
  division by ``C2`` and tends to the linear solution ``-C0 / C1`` as ``C2 -> 0``. If the
  first form is needed and ``C2 == 0`` exactly (only with ``D_SE = 0``), the linear
  solution ``v = -C0 / C1`` is used (``v = 0`` if ``C1 == 0`` too).
* Eccentric Hill constant ``B_e`` with ``a F_isom + A_rel == 0`` (F_isom underflowed to 0):
  ``B_e = 0``; the hyperbola factor ``l_opt B / (l_opt B - v)`` is taken as 1 where its
  denominator is 0 (only possible at ``v = 0``), which gives the isometric force.
* An eccentric root that comes out ``<= 0`` (the case ``mtc_model_matlab.m`` only warns
  about) is kept, as in the original code; it has not been observed in random tests.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .params import ActivationParams, HillParams, HillParamsArray

__all__ = [
    "F_CE",
    "F_PEE",
    "F_SDE",
    "F_SEE",
    "F_isom",
    "MTUState",
    "activation",
    "contraction",
    "contraction_velocity",
    "derivatives",
    "eccentric_hill_constants",
    "hill_constants",
    "mtu_force",
]

Params = HillParams | HillParamsArray
ArrayLike = Any

_DEFAULT_ACT = ActivationParams()


def _f(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def F_isom(l_CE: ArrayLike, params: Params) -> np.ndarray:
    """Isometric force-length relation ``exp(-|(l_CE/l_opt - 1)/dW|^nu)`` [-].

    Descending-limb parameters (dW_des, nu_des) for ``l_CE >= l_opt``, ascending ones
    otherwise.

    Args:
        l_CE: CE length [m].
        params: Muscle parameters.

    Returns:
        F_isom in [0, 1], 1 at ``l_CE = l_opt``.
    """
    l_CE = _f(l_CE)
    des = l_CE >= params.l_opt
    dW = np.where(des, params.dW_des, params.dW_asc)
    nu = np.where(des, params.nu_des, params.nu_asc)
    with np.errstate(over="ignore"):
        return np.exp(-(np.abs((l_CE / params.l_opt - 1.0) / dW) ** nu))


def F_PEE(l_CE: ArrayLike, params: Params) -> np.ndarray:
    """Parallel elastic force ``K_PEE (l_CE - L_PEE0 l_opt)^nu_PEE`` (0 below rest length) [N].

    Args:
        l_CE: CE length [m].
        params: Muscle parameters.

    Returns:
        F_PEE >= 0.
    """
    l_CE = _f(l_CE)
    stretch = np.maximum(l_CE - params.l_PEE0, 0.0)
    return params.K_PEE * stretch**params.nu_PEE


def F_SEE(l_MTC: ArrayLike, l_CE: ArrayLike, params: Params) -> np.ndarray:
    """Serial elastic (tendon) force [N], with ``l_SEE = |l_MTC - l_CE|``.

    0 for ``l_SEE <= l_SEE0``; ``K_nl (l_SEE - l_SEE0)^nu_SEE`` below ``l_nll``;
    ``dF_SEE0 + K_l (l_SEE - l_nll)`` above. (The absolute value follows the original code,
    so a CE longer than the MTC by more than l_SEE0 also stretches the SEE.)

    Args:
        l_MTC: Muscle-tendon-complex length [m].
        l_CE: CE length [m].
        params: Muscle parameters.

    Returns:
        F_SEE >= 0.
    """
    l_SEE = np.abs(_f(l_MTC) - _f(l_CE))
    # Cap the nonlinear part's base at the transition so no overflow happens in the branch
    # np.where discards.
    nl_stretch = np.clip(l_SEE - params.l_SEE0, 0.0, params.l_nll - params.l_SEE0)
    f_nl = params.K_nl * nl_stretch**params.nu_SEE
    f_l = params.dF_SEE0 + params.K_l * (l_SEE - params.l_nll)
    return np.where(l_SEE <= params.l_SEE0, 0.0, np.where(l_SEE < params.l_nll, f_nl, f_l))


def F_SDE(dl_MTC: ArrayLike, v: ArrayLike, F_CE: ArrayLike, F_PEE: ArrayLike, params: Params) -> np.ndarray:
    """Serial damping force ``d_max ((1 - R_SE)(F_CE + F_PEE)/F_max + R_SE)(dl_MTC - v)`` [N].

    Args:
        dl_MTC: MTC lengthening velocity [m/s].
        v: CE velocity [m/s].
        F_CE: CE force [N].
        F_PEE: PEE force [N].
        params: Muscle parameters.

    Returns:
        F_SDE.
    """
    rel = (1.0 - params.R_SE) * (_f(F_CE) + _f(F_PEE)) / params.F_max + params.R_SE
    return params.d_max * rel * (_f(dl_MTC) - _f(v))


def hill_constants(
    a: ArrayLike, l_CE: ArrayLike, params: Params, f_isom: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Concentric Hill constants ``(A_rel, B_rel)`` [-], [1/s].

    ``A_rel = A_rel0 L_A (1 + 3a)/4`` with ``L_A = 1`` for ``l_CE < l_opt`` else F_isom;
    ``B_rel = B_rel0 (3 + 4a)/7``.

    Args:
        a: Activation [-].
        l_CE: CE length [m].
        params: Muscle parameters.
        f_isom: F_isom at l_CE if already computed.

    Returns:
        ``(A_rel, B_rel)``.
    """
    a = _f(a)
    l_CE = _f(l_CE)
    fi = F_isom(l_CE, params) if f_isom is None else _f(f_isom)
    L_A = np.where(l_CE < params.l_opt, 1.0, fi)
    A_rel = params.A_rel0 * L_A * (1.0 + 3.0 * a) / 4.0
    B_rel = params.B_rel0 * (3.0 + 4.0 * a) / 7.0
    return A_rel, B_rel


def eccentric_hill_constants(
    a: ArrayLike, f_isom: ArrayLike, A_rel: ArrayLike, B_rel: ArrayLike, params: Params
) -> tuple[np.ndarray, np.ndarray]:
    """Eccentric Hill constants ``(A_e, B_e)`` from the concentric ones.

    ``A_e = -F_e a F_isom``; ``B_e = a F_isom (1 - F_e) B_rel / (S_e (a F_isom + A_rel))``
    (``B_e = 0`` where the denominator is 0).

    Args:
        a: Activation [-].
        f_isom: F_isom [-].
        A_rel: Concentric A_rel [-].
        B_rel: Concentric B_rel [1/s].
        params: Muscle parameters.

    Returns:
        ``(A_e, B_e)``, both <= 0.
    """
    aF = _f(a) * _f(f_isom)
    A_e = -params.F_e * aF
    den = params.S_e * (aF + _f(A_rel))
    nz = den != 0
    B_e = np.where(nz, aF * (1.0 - params.F_e) * _f(B_rel) / np.where(nz, den, 1.0), 0.0)
    return A_e, B_e


def F_CE(v: ArrayLike, a: ArrayLike, f_isom: ArrayLike, A: ArrayLike, B: ArrayLike, params: Params) -> np.ndarray:
    """CE force ``F_max ((a F_isom + A) / (1 - v/(l_opt B)) - A)`` [N].

    Pass the concentric constants for ``v <= 0`` and the eccentric ones for ``v > 0``.
    Evaluated as ``F_max ((a F_isom + A) h - A)`` with ``h = l_opt B / (l_opt B - v)``,
    ``h = 1`` where ``l_opt B - v == 0`` (only at ``v = 0, B = 0`` on the right branch).

    Args:
        v: CE velocity [m/s].
        a: Activation [-].
        f_isom: F_isom [-].
        A: Hill constant A (A_rel or A_e) [-].
        B: Hill constant B (B_rel or B_e) [1/s].
        params: Muscle parameters.

    Returns:
        F_CE.
    """
    lB = params.l_opt * _f(B)
    den = lB - _f(v)
    nz = den != 0
    h = np.where(nz, lB / np.where(nz, den, 1.0), 1.0)
    A = _f(A)
    return params.F_max * ((_f(a) * _f(f_isom) + A) * h - A)


def _branch_velocity(
    lB: np.ndarray,
    aF: np.ndarray,
    A: np.ndarray,
    f_see: np.ndarray,
    f_pee: np.ndarray,
    dl_MTC: np.ndarray,
    s: float,
    params: Params,
) -> tuple[np.ndarray, np.ndarray]:
    """Root of ``C2 v^2 + C1 v + C0 = 0`` for one branch (s = -1 concentric, +1 eccentric).

    Returns ``(v, ok)``; ``ok`` is False where the discriminant is negative (then v = 0).
    """
    F_max, d_max, R_SE = params.F_max, params.d_max, params.R_SE
    fpee_rel = f_pee / F_max
    D0 = lB * d_max * (R_SE + (1.0 - R_SE) * (aF + fpee_rel))
    C2 = d_max * (R_SE - (A - fpee_rel) * (1.0 - R_SE))
    C1 = -C2 * dl_MTC - D0 - f_see + f_pee - F_max * A
    C0 = D0 * dl_MTC + lB * (f_see - f_pee - F_max * aF)
    disc = C1 * C1 - 4.0 * C2 * C0
    ok = disc >= 0.0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    use_alt = s * C1 > 0.0  # then |-C1 - s sq| = |C1| + sq > 0
    v_alt = 2.0 * C0 / np.where(use_alt, -C1 - s * sq, 1.0)
    c2_nz = C2 != 0.0
    v_std = (-C1 + s * sq) / np.where(c2_nz, 2.0 * C2, 1.0)
    c1_nz = C1 != 0.0
    v_lin = np.where(c1_nz, -C0 / np.where(c1_nz, C1, 1.0), 0.0)
    v = np.where(use_alt, v_alt, np.where(c2_nz, v_std, v_lin))
    return np.where(ok, v, 0.0), ok


class MTUState(NamedTuple):
    """Everything :func:`contraction` computes, all arrays of the broadcast shape.

    Attributes:
        v: CE velocity dl_CE/dt [m/s].
        F_MTU: Muscle-tendon force F_SEE + F_SDE [N].
        F_SEE: Serial elastic force [N].
        F_SDE: Serial damping force [N].
        F_CE: Contractile force [N].
        F_PEE: Parallel elastic force [N].
        F_isom: Force-length factor [-].
        A: Hill constant A used (concentric A_rel or eccentric A_e) [-].
        B: Hill constant B used (concentric B_rel or eccentric B_e) [1/s].
        eccentric: True where the eccentric branch was used (v > 0).
        guarded: True where a negative discriminant forced v = 0 (force balance not exact).
    """

    v: np.ndarray
    F_MTU: np.ndarray
    F_SEE: np.ndarray
    F_SDE: np.ndarray
    F_CE: np.ndarray
    F_PEE: np.ndarray
    F_isom: np.ndarray
    A: np.ndarray
    B: np.ndarray
    eccentric: np.ndarray
    guarded: np.ndarray


def contraction(l_MTC: ArrayLike, dl_MTC: ArrayLike, a: ArrayLike, l_CE: ArrayLike, params: Params) -> MTUState:
    """Contraction dynamics: CE velocity from the force balance, and all element forces.

    Solves ``F_SEE + F_SDE = F_CE + F_PEE`` for ``v`` explicitly (quadratic in v), first
    with the concentric Hill constants; if that gives ``v > 0``, again with the eccentric
    ones taking the other root. See the module docstring for the guards.

    Args:
        l_MTC: MTC length [m].
        dl_MTC: MTC lengthening velocity [m/s].
        a: Activation [-] (used as given; :func:`activation` clamps it to [a0, 1]).
        l_CE: CE length [m].
        params: Muscle parameters.

    Returns:
        An :class:`MTUState`.
    """
    l_MTC, dl_MTC, a, l_CE = np.broadcast_arrays(_f(l_MTC), _f(dl_MTC), _f(a), _f(l_CE))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        fi = F_isom(l_CE, params)
        fp = F_PEE(l_CE, params)
        fs = F_SEE(l_MTC, l_CE, params)
        aF = a * fi
        A_c, B_c = hill_constants(a, l_CE, params, fi)
        v_c, ok_c = _branch_velocity(params.l_opt * B_c, aF, A_c, fs, fp, dl_MTC, -1.0, params)
        ecc = v_c > 0.0
        if np.any(ecc):
            A_e, B_e = eccentric_hill_constants(a, fi, A_c, B_c, params)
            v_e, ok_e = _branch_velocity(params.l_opt * B_e, aF, A_e, fs, fp, dl_MTC, 1.0, params)
            v = np.where(ecc, v_e, v_c)
            ok = np.where(ecc, ok_e, ok_c)
            A = np.where(ecc, A_e, A_c)
            B = np.where(ecc, B_e, B_c)
        else:
            v, ok, A, B = v_c, ok_c, A_c, B_c
        fce = F_CE(v, a, fi, A, B, params)
        fsde = F_SDE(dl_MTC, v, fce, fp, params)
    return MTUState(
        v=np.asarray(v),
        F_MTU=np.asarray(fs + fsde),
        F_SEE=np.asarray(fs),
        F_SDE=np.asarray(fsde),
        F_CE=np.asarray(fce),
        F_PEE=np.asarray(fp),
        F_isom=np.asarray(fi),
        A=np.asarray(A),
        B=np.asarray(B),
        eccentric=np.asarray(ecc),
        guarded=np.asarray(~ok),
    )


def contraction_velocity(
    l_MTC: ArrayLike, dl_MTC: ArrayLike, a: ArrayLike, l_CE: ArrayLike, params: Params
) -> np.ndarray:
    """CE velocity ``v = dl_CE/dt`` [m/s] (see :func:`contraction`)."""
    return contraction(l_MTC, dl_MTC, a, l_CE, params).v


def mtu_force(l_MTC: ArrayLike, dl_MTC: ArrayLike, a: ArrayLike, l_CE: ArrayLike, params: Params) -> np.ndarray:
    """Muscle-tendon force ``F_MTU = F_SEE + F_SDE`` [N] (see :func:`contraction`)."""
    return contraction(l_MTC, dl_MTC, a, l_CE, params).F_MTU


def _rho(l_CE: np.ndarray, params: Params, act: ActivationParams) -> np.ndarray:
    """Hatze rho(l_CE); l_CE/l_opt clipped at 0 (and below k for the full form)."""
    l_rel = np.maximum(_f(l_CE) / params.l_opt, 0.0)
    if act.full_hatze:
        l_rel = np.minimum(l_rel, act.k * (1.0 - 1e-9))
        return act.rho_opt * (act.k - 1.0) / (act.k - l_rel) * l_rel
    return act.rho_opt * l_rel


def activation(
    gamma: ArrayLike, l_CE: ArrayLike, params: Params, act_params: ActivationParams | None = None
) -> np.ndarray:
    """Hatze activation ``a = (a0 + w)/(1 + w)``, ``w = (gamma rho(l_CE))^nu``.

    gamma is clamped to ``[gamma_min, gamma_max]`` first and a to ``[a0, a_max]`` after.
    ``l_CE/l_opt`` is clipped at 0 (negative lengths are unphysical) and, for the full Hatze
    form, just below ``k`` where its rho has a pole. Evaluated as
    ``1 - (1 - a0)/(1 + w)`` (the same number, no inf/inf for huge w).

    Args:
        gamma: Normalised calcium concentration [-].
        l_CE: CE length [m].
        params: Muscle parameters (l_opt is used).
        act_params: Activation parameters (defaults: :class:`ActivationParams`).

    Returns:
        Activation a.
    """
    act = _DEFAULT_ACT if act_params is None else act_params
    g = np.clip(_f(gamma), act.gamma_min, act.gamma_max)
    with np.errstate(over="ignore"):
        w = (g * _rho(l_CE, params, act)) ** act.nu
    a = 1.0 - (1.0 - act.a0) / (1.0 + w)
    return np.clip(a, act.a0, act.a_max)


def derivatives(
    l_MTC: ArrayLike,
    dl_MTC: ArrayLike,
    gamma: ArrayLike,
    l_CE: ArrayLike,
    u: ArrayLike,
    params: Params,
    act_params: ActivationParams | None = None,
    *,
    backend: str = "numpy",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State derivative of the muscle and its force.

    ``dgamma/dt = M_H (u - gamma)`` with u clipped to [0, 1]; ``dl_CE/dt = v`` from
    :func:`contraction` at ``a = activation(gamma, l_CE)``.

    Args:
        l_MTC: MTC length [m], shape ``(batch..., n_muscles)`` (or anything broadcastable).
        dl_MTC: MTC lengthening velocity [m/s].
        gamma: Calcium state [-].
        l_CE: CE length state [m].
        u: Neural stimulation [-] (clipped to [0, 1]).
        params: Muscle parameters (:class:`HillParams` or :class:`HillParamsArray`).
        act_params: Activation parameters (defaults: :class:`ActivationParams`).
        backend: ``"numpy"`` (this reference implementation) or ``"numba"`` (compiled kernel,
            same numbers to ~1e-15; see :mod:`myomorph.muscles.fast`).

    Returns:
        ``(dgamma, dl_CE, F_MTU)``, each of the broadcast shape.
    """
    act = _DEFAULT_ACT if act_params is None else act_params
    if backend == "numba":
        from . import fast

        return fast.derivatives(l_MTC, dl_MTC, gamma, l_CE, u, params, act)
    if backend != "numpy":
        raise ValueError(f"backend must be 'numpy' or 'numba', got {backend!r}")
    shape = np.broadcast_shapes(
        np.shape(l_MTC), np.shape(dl_MTC), np.shape(gamma), np.shape(l_CE), np.shape(u), np.shape(params.F_max)
    )
    gamma = np.broadcast_to(_f(gamma), shape)
    u = np.clip(_f(u), 0.0, 1.0)
    dgamma = np.asarray(act.M_H * (u - gamma))
    a = activation(gamma, l_CE, params, act)
    res = contraction(l_MTC, dl_MTC, a, l_CE, params)
    return dgamma, res.v, res.F_MTU
