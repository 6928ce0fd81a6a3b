"""Tests of the Hill-type muscle-tendon model (myomorph.muscles), NumPy reference backend.

Reference values: REFERENCE.md section 3 (mus01 set, l_MTC = 0.264 m). They are published
with 4-6 significant digits; :func:`assert_published` requires our value to round to the
published one (error at most half a unit of its last digit) and to be within 1e-4 relative.
The reference values give the activation a directly (not gamma), so they are checked with
``a`` passed straight to the contraction dynamics.
"""

from __future__ import annotations

import decimal
import math

import numpy as np
import pytest

from myomorph.muscles import (
    HILL_FIELDS,
    ActivationParams,
    HillParams,
    F_CE,
    F_isom,
    F_PEE,
    F_SEE,
    activation,
    contraction,
    derivatives,
    equilibrium_l_ce,
    equilibrium_state,
    hill_constants,
    make_state,
    mus01,
    stack_params,
    standard,
    static_residual,
    step,
)
from myomorph.muscles import hill

L_MTC_REF = 0.264


def assert_published(value: float, published: str) -> None:
    """``value`` agrees with the published decimal string to its precision (and 1e-4 rel)."""
    ref = float(published)
    half_unit = 0.5 * 10.0 ** decimal.Decimal(published).as_tuple().exponent
    tol = min(half_unit, 1e-4 * abs(ref))
    assert abs(float(value) - ref) <= tol, f"{value!r} vs published {published} (tol {tol:g})"


def balance_scale(r) -> np.ndarray:
    return np.abs(r.F_SEE) + np.abs(r.F_SDE) + np.abs(r.F_CE) + np.abs(r.F_PEE)


# --------------------------------------------------------------------------- parameters


def test_derived_constants_mus01():
    p = mus01()
    assert_published(p.K_PEE, "8.1436e6")
    assert_published(p.d_max, "514.49")
    assert_published(p.K_nl, "1.2432e8")
    assert_published(p.K_l, "1.9425e5")
    assert p.nu_SEE == 2.5
    # independent hand evaluation of the definitions
    assert math.isclose(p.K_PEE, 2.0 * 1420 / (0.092 * (0.35 + 1 - 0.9)) ** 2.5, rel_tol=1e-14)
    assert math.isclose(p.K_l, 568 / (0.017 * 0.172), rel_tol=1e-14)


def test_named_sets():
    p, s = mus01(), standard()
    assert (p.F_max, p.l_opt, p.l_SEE0, p.dF_SEE0) == (1420.0, 0.092, 0.172, 568.0)
    assert (s.dW_des, s.A_rel0, s.B_rel0, s.L_PEE0, s.l_SEE0) == (0.45, 0.2, 2.0, 0.95, 0.182)
    assert standard(F_max=1000.0).dF_SEE0 == pytest.approx(400.0)
    assert s.dF_SEE0 == pytest.approx(0.4 * s.F_max)
    assert HillParams.from_dict(p.to_dict()) == p
    assert set(p.to_dict()) == set(HILL_FIELDS)


@pytest.mark.parametrize(
    "field, value",
    [
        ("l_opt", -0.1),
        ("F_max", -1420.0),
        ("F_max", 0.0),
        ("l_SEE0", 0.0),
        ("R_SE", 1.5),
        ("dU_l", float("nan")),
        ("F_e", 0.5),
    ],
)
def test_bad_values_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        mus01(**{field: value})
    d = mus01().to_dict()
    d[field] = value
    with pytest.raises(ValueError, match=field):
        HillParams.from_dict(d)


def test_bad_dicts():
    d = mus01().to_dict()
    del d["l_opt"]
    with pytest.raises(ValueError, match="missing.*l_opt"):
        HillParams.from_dict(d)
    d = mus01().to_dict()
    d["l_optimal"] = 0.1
    with pytest.raises(ValueError, match="unknown.*l_optimal"):
        HillParams.from_dict(d)
    d = mus01().to_dict()
    d["F_max"] = "1420"
    with pytest.raises(ValueError, match="F_max"):
        HillParams.from_dict(d)
    with pytest.raises(ValueError, match="dW_des.*L_PEE0"):
        mus01(L_PEE0=1.5)
    with pytest.raises(ValueError, match="unknown"):
        mus01(Fmax=1.0)
    with pytest.raises(ValueError, match="a0"):
        ActivationParams(a0=-0.1)
    with pytest.raises(ValueError, match="unknown.*M"):
        ActivationParams.from_dict({"M": 11.3})
    with pytest.raises(ValueError):
        stack_params([])


def test_params_are_frozen():
    p = mus01()
    with pytest.raises(AttributeError):
        p.F_max = 1.0  # type: ignore[misc]
    P = stack_params([p, standard()])
    with pytest.raises(ValueError):
        P.F_max[0] = 1.0


# --------------------------------------------------------------------------- reference values


@pytest.mark.parametrize(
    "a, l_ce_pub, f_pub",
    [(0.01, "0.089397", "42.98"), (0.5, "0.084012", "699.66"), (1.0, "0.080620", "1358.68")],
)
def test_static_equilibrium_reference(a, l_ce_pub, f_pub):
    p = mus01()
    l_ce = equilibrium_l_ce(L_MTC_REF, a, p)
    assert_published(l_ce, l_ce_pub)
    assert abs(static_residual(l_ce, L_MTC_REF, a, p)) < 1e-6  # N; 1e-12 m x 2e5 N/m
    r = contraction(L_MTC_REF, 0.0, a, l_ce, p)
    assert_published(r.F_MTU, f_pub)
    assert_published(F_SEE(L_MTC_REF, l_ce, p), f_pub)
    assert abs(r.v) < 1e-9  # at rest in equilibrium
    assert not r.guarded


def test_equilibrium_vectorised_matches_scalar():
    p = mus01()
    a = np.array([[0.01, 0.5, 1.0], [0.2, 0.3, 0.9]])
    l = np.array([[0.264], [0.27]])
    vec = equilibrium_l_ce(l, a, p)
    assert vec.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            assert vec[i, j] == pytest.approx(float(equilibrium_l_ce(l[i, 0], a[i, j], p)), abs=2e-12)


@pytest.mark.parametrize(
    "dl_mtc, v_pub, f_pub",
    [(-0.1, "-0.20550", "530.29"), (0.1, "-0.18776", "570.00")],
)
def test_dynamic_reference(dl_mtc, v_pub, f_pub):
    p = mus01()
    r = contraction(L_MTC_REF, dl_mtc, 1.0, 0.085, p)
    assert_published(r.v, v_pub)
    assert_published(r.F_MTU, f_pub)
    assert not r.eccentric and not r.guarded
    assert abs(r.F_SEE + r.F_SDE - r.F_CE - r.F_PEE) <= 1e-12 * balance_scale(r)


def test_isometric_force_at_optimal_length():
    p = mus01()
    assert F_isom(p.l_opt, p) == 1.0
    A, B = hill_constants(1.0, p.l_opt, p)
    assert F_CE(0.0, 1.0, 1.0, A, B, p) == pytest.approx(p.F_max, rel=1e-15)
    # Through the full model: choose l_MTC so the SEE carries F_max + F_PEE(l_opt) with
    # l_CE = l_opt (SEE in its linear part: l_SEE = l_nll + (F - dF_SEE0) / K_l).
    F_target = p.F_max + float(F_PEE(p.l_opt, p))
    l_see = p.l_nll + (F_target - p.dF_SEE0) / p.K_l
    r = contraction(p.l_opt + l_see, 0.0, 1.0, p.l_opt, p)
    assert abs(r.v) < 1e-12
    assert r.F_CE == pytest.approx(p.F_max, rel=1e-9)
    assert r.F_MTU == pytest.approx(F_target, rel=1e-12)


def test_element_curves_by_hand():
    p = mus01()
    x = 1.1 * p.l_opt
    assert F_isom(x, p) == pytest.approx(math.exp(-((0.1 / 0.35) ** 1.5)), rel=1e-14)
    assert F_isom(0.8 * p.l_opt, p) == pytest.approx(math.exp(-((0.2 / 0.35) ** 3)), rel=1e-14)
    assert F_PEE(0.85 * p.l_opt, p) == 0.0
    assert F_PEE(x, p) == pytest.approx(p.K_PEE * (x - 0.9 * p.l_opt) ** 2.5, rel=1e-14)
    assert F_SEE(0.26, 0.26 - 0.17, p) == 0.0
    l_see = 0.175
    assert F_SEE(0.1 + l_see, 0.1, p) == pytest.approx(p.K_nl * (l_see - 0.172) ** 2.5, rel=1e-12)
    l_see = 0.185
    assert F_SEE(0.1 + l_see, 0.1, p) == pytest.approx(568 + p.K_l * (l_see - 1.0425 * 0.172), rel=1e-12)
    # SEE force is continuous at the nonlinear-linear transition
    l_nll = p.l_nll
    assert F_SEE(l_nll * (1 - 1e-12), 0.0, p) == pytest.approx(F_SEE(l_nll, 0.0, p), rel=1e-9)


def test_eccentric_branch():
    p = mus01()
    a = 0.5
    r = contraction(0.264, 0.5, a, 0.0835, p)  # fast stretch
    assert r.eccentric and r.v > 0 and not r.guarded
    fi = float(r.F_isom)
    # eccentric CE force lies between the isometric force and the asymptote F_e a F_isom F_max
    assert a * fi * p.F_max < r.F_CE < p.F_e * a * fi * p.F_max
    assert abs(r.F_SEE + r.F_SDE - r.F_CE - r.F_PEE) <= 1e-12 * balance_scale(r)
    # v is continuous through the concentric/eccentric switch
    dls = np.linspace(-0.05, 0.05, 2001)
    v = contraction(0.264, dls, a, 0.0835, p).v
    assert np.all(np.diff(v) > 0)
    assert np.max(np.abs(np.diff(v))) < 1e-3


# --------------------------------------------------------------------------- activation


def test_activation_values():
    p = mus01()
    act = ActivationParams()
    w = (1.0 * 1.37e-4 * 5.27e4 * 1.0) ** 3
    assert activation(1.0, p.l_opt, p) == pytest.approx((0.005 + w) / (1 + w), rel=1e-14)
    # the full Hatze form coincides at l_CE = l_opt ((k - 1)/(k - 1) = 1)
    full = ActivationParams(full_hatze=True)
    for g in (0.05, 0.3, 1.0):
        assert activation(g, p.l_opt, p, full) == pytest.approx(activation(g, p.l_opt, p, act), rel=1e-14)
    assert activation(0.3, 1.2 * p.l_opt, p, full) > activation(0.3, 1.2 * p.l_opt, p, act)
    # clamps: gamma below 0.01 acts as 0.01, a stays in [a0, 1]
    assert activation(-5.0, p.l_opt, p) == activation(0.01, p.l_opt, p)
    assert activation(7.0, p.l_opt, p) == activation(1.0, p.l_opt, p)
    a = activation(np.linspace(-1, 2, 101), np.linspace(-1, 10, 101), p, full)
    assert np.all((a >= 0.005) & (a <= 1.0))
    # With gamma in [0.01, 1], a = 1 is out of reach; the a = 1.0 reference values need a directly.
    assert activation(1.0, 0.080620, p) < 0.997
    dg, _, _ = derivatives(0.264, 0.0, 0.4, 0.085, 0.9, p)
    assert dg == pytest.approx(11.3 * 0.5)
    dg, _, _ = derivatives(0.264, 0.0, 0.4, 0.085, 3.0, p)  # u clipped to 1
    assert dg == pytest.approx(11.3 * 0.6)


def test_equilibrium_state_with_hatze():
    P = stack_params([mus01(), standard()])
    l_mtc = np.array([[0.264, 0.27], [0.26, 0.28]])
    gamma = np.array([[0.01, 0.5], [1.0, 0.2]])
    x = equilibrium_state(l_mtc, gamma, P)
    assert x.shape == (2, 2, 2)
    g, l_ce = x[..., 0, :], x[..., 1, :]
    np.testing.assert_array_equal(g, gamma)
    a = activation(g, l_ce, P)
    assert np.all(np.abs(static_residual(l_ce, l_mtc, a, P)) < 1e-6)
    dg, v, F = derivatives(l_mtc, 0.0, g, l_ce, gamma, P)  # u = gamma: steady state
    np.testing.assert_array_equal(dg, 0.0)
    assert np.all(np.abs(v) < 1e-9)
    np.testing.assert_allclose(F, F_SEE(l_mtc, l_ce, P), rtol=1e-9)


def test_equilibrium_without_taut_tendon():
    p = mus01()
    with pytest.raises(ValueError, match="no static equilibrium"):
        equilibrium_l_ce([0.264, 0.15], 0.5, p)
    out = equilibrium_l_ce([0.264, 0.15], 0.5, p, on_failure="nan")
    assert np.isfinite(out[0]) and np.isnan(out[1])


# --------------------------------------------------------------------------- batches and guards


def test_stacked_params_broadcast_like_single_muscles():
    muscles = [mus01(), standard(), mus01(F_max=700.0, l_opt=0.06, l_SEE0=0.2, dF_SEE0=280.0)]
    P = stack_params(muscles)
    rng = np.random.default_rng(1)
    shape = (5, 3)
    l = rng.uniform(0.24, 0.29, shape)
    dl = rng.uniform(-0.3, 0.3, shape)
    g = rng.uniform(0, 1, shape)
    lce = rng.uniform(0.06, 0.1, shape)
    u = rng.uniform(0, 1, shape)
    out = derivatives(l, dl, g, lce, u, P)
    assert all(o.shape == shape for o in out)
    for j, m in enumerate(muscles):
        ref = derivatives(l[:, j], dl[:, j], g[:, j], lce[:, j], u[:, j], m)
        for o, rj in zip(out, ref):
            np.testing.assert_array_equal(o[:, j], rj)


def random_states(n: int, seed: int = 0):
    """Random states over physiological and far-out ranges (negative and huge lengths too)."""
    rng = np.random.default_rng(seed)
    mag = lambda lo, hi: np.sign(rng.uniform(-1, 1, n)) * 10.0 ** rng.uniform(lo, hi, n)  # noqa: E731
    l_mtc = np.where(rng.uniform(size=n) < 0.5, rng.uniform(0.2, 0.32, n), mag(-6, 2))
    l_ce = np.where(rng.uniform(size=n) < 0.5, rng.uniform(0.0, 0.2, n), mag(-6, 2))
    dl = np.where(rng.uniform(size=n) < 0.5, rng.uniform(-1, 1, n), mag(-6, 3))
    dl[:50] = 0.0
    gamma = rng.uniform(-1, 2, n)
    u = rng.uniform(-1, 2, n)
    return l_mtc, dl, gamma, l_ce, u


def test_no_nan_for_random_states():
    P = stack_params([mus01(), standard()])
    n = 100_000
    l_mtc, dl, gamma, l_ce, u = (x.reshape(-1, 2) for x in random_states(n))
    with np.errstate(all="raise", under="ignore"):  # no overflow/invalid/divide warnings either
        out = derivatives(l_mtc, dl, gamma, l_ce, u, P)
        for o in out:
            assert o.shape == (n // 2, 2)
            assert np.all(np.isfinite(o))
        a = activation(gamma, l_ce, P)
        r = contraction(l_mtc, dl, a, l_ce, P)
    for f in r:
        assert np.all(np.isfinite(f))
    # the eccentric root is positive whenever the eccentric branch is taken (hill.py docstring)
    assert not np.any(r.eccentric & (r.v <= 0))
    # the quadratic had real roots for all of these states, and the balance holds
    assert not np.any(r.guarded)
    ok = ~r.guarded
    resid = np.abs(r.F_SEE + r.F_SDE - r.F_CE - r.F_PEE)[ok]
    assert np.all(resid <= 1e-9 * balance_scale(r)[ok] + 1e-9)


def test_one_step_from_random_states_is_finite():
    p = mus01()
    l_mtc, dl, gamma, l_ce, u = random_states(4000, seed=3)
    x = np.stack([gamma, l_ce], axis=-2)[None]  # (1, 2, n): one simulation of n muscles
    for method in ("euler", "rk4"):
        x1, F = step(x, l_mtc[None], dl[None], u[None], 1e-3, p, method, backend="numpy")
        assert x1.shape == x.shape and F.shape == (1, 4000)
        assert np.all(np.isfinite(x1)) and np.all(np.isfinite(F))
        assert np.all((x1[:, 0] >= 0.01) & (x1[:, 0] <= 1.0))


def test_velocity_guards():
    p = mus01()
    # negative discriminant -> v = 0, flagged (crafted, unphysical coefficients: l_opt B < 0)
    lB, aF, A, fs, fp, dl = -0.0773, 0.9985, 0.5407, 928.53, 2013.19, 1.30
    D0 = lB * p.d_max * (p.R_SE + (1 - p.R_SE) * (aF + fp / p.F_max))
    C2 = p.d_max * (p.R_SE - (A - fp / p.F_max) * (1 - p.R_SE))
    C1 = -C2 * dl - D0 - fs + fp - p.F_max * A
    C0 = D0 * dl + lB * (fs - fp - p.F_max * aF)
    assert C1 * C1 - 4 * C2 * C0 < 0
    for s_ in (-1.0, 1.0):
        v, ok = hill._branch_velocity(*(np.array(x) for x in (lB, aF, A, fs, fp, dl)), s_, p)
        assert v == 0.0 and not ok
    # D_SE = 0: no damping, C2 = 0 -> the linear solution (classical Hill inversion)
    q = mus01(D_SE=0.0)
    r = contraction(0.264, 0.0, 0.5, 0.085, q)
    assert r.F_SDE == 0.0 and not r.guarded
    assert r.F_SEE == pytest.approx(r.F_CE + r.F_PEE, rel=1e-12)
    A, B = hill_constants(0.5, 0.085, q)
    fi = F_isom(0.085, q)
    v_hill = q.l_opt * B * (r.F_SEE - r.F_PEE - 0.5 * fi * q.F_max) / (r.F_SEE - r.F_PEE + q.F_max * A)
    assert r.v == pytest.approx(v_hill, rel=1e-12)
    # the cancellation-free root equals the textbook root where both are well conditioned
    rng = np.random.default_rng(0)
    lce = rng.uniform(0.07, 0.1, 200)
    for dl in (-0.3, -0.05, 0.05):
        r = contraction(0.264, dl, 0.6, lce, p)
        assert np.all(np.abs(r.F_SEE + r.F_SDE - r.F_CE - r.F_PEE) <= 1e-10 * balance_scale(r))


# --------------------------------------------------------------------------- simulation


def test_force_balance_at_every_step_of_a_simulation():
    P = stack_params([mus01(), standard(l_SEE0=0.182)])
    dt, n_steps = 1e-3, 400
    t = np.arange(n_steps) * dt
    # 3 simulations x 2 muscles: different stretch amplitudes and stimulation patterns
    amp = np.array([[0.01, 0.02], [0.02, 0.01], [0.03, 0.03]])
    base = np.array([0.264, 0.274])
    freq = np.array([[3.0], [5.0], [2.0]])
    x = equilibrium_state(base + 0 * amp, 0.05, P)
    seen_ecc = seen_conc = False
    for k in range(n_steps):
        ph = 2 * np.pi * freq * t[k]
        l_mtc = base + amp * np.sin(ph)
        dl_mtc = amp * 2 * np.pi * freq * np.cos(ph)
        u = np.where((t[k] // np.array([[0.1], [0.15], [0.07]])) % 2 == 0, 0.9, 0.02) * np.ones((1, 2))
        g, lce = x[..., 0, :], x[..., 1, :]
        r = contraction(l_mtc, dl_mtc, activation(g, lce, P), lce, P)
        assert not np.any(r.guarded)
        resid = np.abs(r.F_SEE + r.F_SDE - r.F_CE - r.F_PEE)
        assert np.all(resid <= 1e-9 * balance_scale(r)), (k, resid.max())
        seen_ecc |= bool(np.any(r.eccentric))
        seen_conc |= bool(np.any(~r.eccentric))
        x, F = step(x, l_mtc, dl_mtc, u, dt, P, backend="numpy")
        np.testing.assert_allclose(F, r.F_MTU, rtol=1e-12, atol=1e-9)  # F at the step's start
    assert seen_ecc and seen_conc
    assert np.all(np.isfinite(x))


def test_step_options():
    p = mus01()
    x = equilibrium_state([[0.264, 0.27]], 0.2, p)
    args = (x, [[0.264, 0.27]], [[0.1, -0.1]], 0.7)
    a2, F2 = step(*args, 1e-3, p, "rk4", n_substeps=2, backend="numpy")
    ad, Fd = step(*args, 1e-3, p, "rk4", backend="numpy")  # default: substep <= 0.5 ms
    np.testing.assert_array_equal(a2, ad)
    np.testing.assert_array_equal(F2, Fd)
    # Euler converges to RK4 as the substep shrinks
    ar, _ = step(*args, 2e-3, p, "rk4", n_substeps=20, backend="numpy")
    e1 = np.abs(step(*args, 2e-3, p, "euler", n_substeps=4, backend="numpy")[0] - ar)[..., 1, :].max()
    e2 = np.abs(step(*args, 2e-3, p, "euler", n_substeps=8, backend="numpy")[0] - ar)[..., 1, :].max()
    assert e2 < 0.6 * e1
    with pytest.raises(ValueError, match="method"):
        step(*args, 1e-3, p, "midpoint")
    with pytest.raises(ValueError, match="dt"):
        step(*args, 0.0, p)
    with pytest.raises(ValueError, match="n_substeps"):
        step(*args, 1e-3, p, n_substeps=0)
    with pytest.raises(ValueError, match="state"):
        step(np.zeros((3, 2)).T[None, :1], 0.264, 0.0, 0.5, 1e-3, p)
    s = make_state([0.1, 0.2], [0.08, 0.09])
    assert s.shape == (2, 2) and s[0, 1] == 0.2 and s[1, 0] == 0.08
