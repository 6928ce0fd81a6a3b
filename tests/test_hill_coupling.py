"""The Hill muscle coupled to MuJoCo tendons (myomorph.morphologies.hill).

The first run on a machine compiles the numba kernels (a few seconds, cached on disk after).
"""

from __future__ import annotations

import pickle

import mujoco
import numpy as np
import pytest

pytest.importorskip("numba")

from hill_recording import RecordingHillMuscle  # noqa: E402

from myomorph.envs import MorphologyEnv  # noqa: E402
from myomorph.morphologies import make_morphology  # noqa: E402
from myomorph.morphologies import hill_kernels as hk  # noqa: E402
from myomorph.morphologies.hill import (  # noqa: E402
    DEFAULT_SUBSTEP,
    MUSCLE_TABLE,
    HillMuscle,
    hill_test_arm,
    muscle_parameters,
    tendon_jacobian,
)
from myomorph.muscles import ActivationParams, equilibrium_state, mus01, stack_params, step  # noqa: E402
from myomorph.muscles import hill as ref  # noqa: E402
from myomorph.muscles.fast import pack_activation, pack_params  # noqa: E402
from myomorph.tasks import Reaching  # noqa: E402

NAMES = ("SF", "SE", "EF", "EE", "BF", "BE")
FLEXORS, EXTENSORS = [0, 2, 4], [1, 3, 5]


def make(morph=None, qvel_noise=0.0, **env_kwargs) -> MorphologyEnv:
    return MorphologyEnv(
        hill_test_arm(), morph if morph is not None else HillMuscle(), Reaching(qvel_noise=qvel_noise), **env_kwargs
    )


def reaching_pattern(steps: int = 90, c: float = 0.01) -> np.ndarray:
    """A triphasic reach (0.9 s): agonist burst, antagonist brake, co-contracted hold."""
    t = np.arange(steps) * c
    u = np.empty((steps, 6))
    phases = (((t < 0.3), (0.5, 0.05)), ((t >= 0.3) & (t < 0.55), (0.1, 0.6)), ((t >= 0.55), (0.35, 0.3)))
    for phase, (ag, an) in phases:
        u[np.ix_(phase, FLEXORS)] = ag
        u[np.ix_(phase, EXTENSORS)] = an
    return u


def run(env: MorphologyEnv, controls: np.ndarray, seed: int = 0):
    env.reset(seed=seed)
    q, infos = [env.data.qpos.copy()], []
    for u in controls:
        _, _, term, _, info = env.step(u)
        assert not info["diverged"], info.get("divergence")
        q.append(env.data.qpos.copy())
        infos.append(info)
    return np.array(q), infos


# --- construction and the force path ------------------------------------------------------------
def test_one_tendon_actuator_per_muscle():
    env = make()
    m = env.model
    assert env.morphology.muscle_names == NAMES
    assert env.action_space.shape == (6,)
    np.testing.assert_array_equal(env.action_space.low, 0.0)
    np.testing.assert_array_equal(env.action_space.high, 1.0)
    for name in NAMES:
        a = m.actuator(name)
        assert m.actuator_trntype[a.id] == mujoco.mjtTrn.mjTRN_TENDON
        assert m.actuator_trnid[a.id, 0] == m.tendon(name).id
        assert m.actuator_gear[a.id, 0] == 1.0
        assert m.actuator_gaintype[a.id] == mujoco.mjtGain.mjGAIN_FIXED and m.actuator_gainprm[a.id, 0] == 1.0
        assert m.actuator_biastype[a.id] == mujoco.mjtBias.mjBIAS_NONE
        assert not m.actuator_ctrllimited[a.id] and not m.actuator_forcelimited[a.id]
        assert m.actuator_dyntype[a.id] == mujoco.mjtDyn.mjDYN_NONE


def test_pull_sign_against_qfrc_actuator_and_a_hand_computed_case():
    env = make(HillMuscle(coupling="start"))
    env.reset(seed=0)
    model, data = env.model, env.data
    force = env.actuator_state()["force"]
    assert np.all(force > 0)  # muscles pull
    np.testing.assert_array_equal(data.ctrl, -force)  # ctrl = -F_MTU
    J = tendon_jacobian(model, data, [model.tendon(t).id for t in NAMES], [0, 1])
    np.testing.assert_allclose(data.qfrc_actuator, J.T @ data.ctrl, rtol=1e-12, atol=1e-12)
    # by hand: at q = 0 the shoulder flexor wraps the 0.04 m shoulder cylinder, so 100 N pull
    # there give +4 N m of flexion (positive shoulder torque) and nothing at the elbow
    data.ctrl[:] = 0.0
    data.ctrl[model.actuator("SF").id] = -100.0
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_actuator, [4.0, 0.0], atol=1e-9)
    data.ctrl[:] = 0.0
    data.ctrl[model.actuator("EE").id] = -100.0  # elbow extensor on the 0.025 m elbow cylinder
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_actuator, [0.0, -2.5], atol=1e-9)


def test_reset_is_static_equilibrium_at_the_initial_length():
    env = make()
    env.reset(seed=0)
    morph = env.morphology
    l_mtc = env.data.ten_length[[env.model.tendon(t).id for t in NAMES]]
    gamma, l_ce = morph.state
    np.testing.assert_array_equal(gamma, 0.01)  # the default initial stimulation (gamma_min)
    expected = equilibrium_state(l_mtc, 0.01, morph.params, morph.act_params)[1]
    np.testing.assert_array_equal(l_ce, expected)
    r = morph.mtu_state(l_mtc, np.zeros(6))
    assert np.abs(r.v).max() < 1e-9  # at rest
    np.testing.assert_allclose(r.F_SEE, r.F_CE + r.F_PEE, rtol=1e-9)
    # a later posture from the task is honoured: equilibrium is resolved at the first force update
    env.reset(seed=0)
    env.data.qpos[:] = [0.8, 0.6]
    morph._need_init = True
    env._forward()
    l_mtc = env.data.ten_length[[env.model.tendon(t).id for t in NAMES]]
    np.testing.assert_array_equal(morph.state[1], equilibrium_state(l_mtc, 0.01, morph.params, morph.act_params)[1])


def test_reset_remembers_the_equilibrium_of_the_same_posture(monkeypatch):
    """A reset to a posture seen before skips the bisection and gives its numbers; a new
    posture, new parameters (a rebuilt env) or an ablation that changes the balance solve anew."""
    env = make()
    calls = []
    original = HillMuscle.equilibrium_l_ce
    monkeypatch.setattr(HillMuscle, "equilibrium_l_ce", lambda self, *a: calls.append(1) or original(self, *a))
    env.reset(seed=0)
    first = env.morphology.state[1].copy()
    for _ in range(3):
        env.reset(seed=0)
        np.testing.assert_array_equal(env.morphology.state[1], first)
    assert len(calls) == 1
    env.data.qpos[:] = [0.8, 0.6]
    env.morphology._need_init = True
    env._forward()
    assert len(calls) == 2 and np.abs(env.morphology.state[1] - first).max() > 1e-3
    env.morphology._S[:, 1] = 0.0  # overwriting the state leaves the remembered value
    env.reset(seed=0)
    np.testing.assert_array_equal(env.morphology.state[1], first)
    assert len(calls) == 2
    other = make(HillMuscle(ablate=("activation",)))
    other.reset(seed=0)
    assert len(calls) == 3


def test_observation_and_actuator_info():
    env = make()
    obs, info = env.reset(seed=0)
    names = [n for n, _ in env.obs_layout]
    assert names[2:6] == ["muscle_length", "muscle_velocity", "muscle_force", "muscle_activation"]
    act = info["actuator"]
    assert set(act) == {"joint_torque", "activation", "length", "velocity", "force"}
    layout = dict(env.obs_layout)
    for key, term in (
        ("length", "muscle_length"),
        ("velocity", "muscle_velocity"),
        ("force", "muscle_force"),
        ("activation", "muscle_activation"),
    ):
        np.testing.assert_array_equal(act[key], obs[layout[term]])
        assert np.shares_memory(act[key], obs)  # views of the observation block, as in muscle.py
    np.testing.assert_array_equal(act["joint_torque"], env.data.qfrc_actuator)
    np.testing.assert_array_equal(act["length"], env.morphology.state[1])
    assert np.all((act["activation"] > 0.005) & (act["activation"] < 0.006))


def test_default_parameters_follow_the_published_table_and_the_length_rule():
    env = make()
    morph = env.morphology
    for row, name in zip(morph.parameter_table(), NAMES):
        pcsa, r_lo, r_hi = MUSCLE_TABLE[name]
        assert row["F_max"] == pytest.approx(31.8 * pcsa)
        assert (row["L_min"] - row["l_SEE0"]) / row["l_opt"] == pytest.approx(r_lo)
        assert (row["L_max"] - row["l_SEE0"]) / row["l_opt"] == pytest.approx(r_hi)
        assert 0.75 < row["rest_fibre"] < 1.25  # near l_opt at the rest posture
    p = morph.params
    np.testing.assert_allclose(p.dF_SEE0, 0.4 * p.F_max)
    for field in ("dW_des", "nu_asc", "A_rel0", "B_rel0", "L_PEE0", "D_SE", "dU_nll"):
        np.testing.assert_array_equal(getattr(p, field), getattr(mus01(), field))


def test_parameter_overrides_and_validation():
    env = make(HillMuscle(params={"SF": {"F_max": 900.0}, "EE": {"l_opt": 0.15, "l_SEE0": 0.3}}))
    p = env.morphology.params
    assert p.F_max[0] == 900.0 and p.dF_SEE0[0] == pytest.approx(360.0)
    assert p.l_opt[3] == 0.15 and p.l_SEE0[3] == 0.3
    with pytest.raises(ValueError, match="'l_opt'"):
        HillMuscle(params={"SF": {"l_opt": -0.1}})
    with pytest.raises(ValueError, match="'F_max'"):
        HillMuscle(params={"BE": {"F_max": -5.0}})
    with pytest.raises(ValueError, match="unknown parameter field"):
        HillMuscle(params={"SF": {"Fmax": 5.0}})
    with pytest.raises(ValueError, match="unknown muscle"):
        make(HillMuscle(params={"XX": {"F_max": 5.0}}))
    with pytest.raises(ValueError, match="missing field.*F_max"):
        muscle_parameters(["XX"], np.array([0.3]), np.array([0.35]))
    with pytest.raises(ValueError, match="does not change"):
        muscle_parameters(["SF"], np.array([0.30]), np.array([0.30]))
    wide = muscle_parameters(["SF"], np.array([0.10]), np.array([0.34]))  # arm26-like excursion: capped
    assert wide.l_SEE0[0] == pytest.approx(0.4 * 0.22) and wide.l_opt[0] == pytest.approx(0.6 * 0.22 / 0.95)
    with pytest.raises(ValueError, match="ablation"):
        HillMuscle(ablate=("fx",))
    with pytest.raises(ValueError, match="method"):
        HillMuscle(method="rk45")
    with pytest.raises(ValueError, match="hill"):
        make_morphology("hill", nonsense=1)
    assert isinstance(make_morphology("hill"), HillMuscle)


def test_kernel_equals_myomorph_muscles_step():
    P = stack_params([mus01(), mus01(F_max=700.0, l_opt=0.06, l_SEE0=0.2, dF_SEE0=280.0)])
    rng = np.random.default_rng(0)
    m = 500
    L, DL = rng.uniform(0.2, 0.32, (m, 2)), rng.uniform(-1, 1, (m, 2))
    G, X, U = rng.uniform(0, 1, (m, 2)), rng.uniform(0.05, 0.12, (m, 2)), rng.uniform(0, 1, (m, 2))
    for method, code in (("euler", 0), ("rk4", 1)):
        expected, F = step(np.stack([G, X], axis=-2), L, DL, U, 1e-3, P, method, n_substeps=3, backend="numba")
        S, W = np.zeros((2, 2, m, 2)), np.zeros((7, m, 2))
        S[0, 0], S[0, 1], W[0], W[1], W[2] = G, X, U, L, DL
        hk.step_kernel(S, W, 0, 1e-3, 3, code, 0, 0, pack_params(P), pack_activation(ActivationParams()))
        np.testing.assert_array_equal(S[1, 0], expected[..., 0, :])
        np.testing.assert_array_equal(S[1, 1], expected[..., 1, :])
        np.testing.assert_array_equal(W[3], F)
        np.testing.assert_array_equal(W[6], F)  # average = 0: the force at the start


def test_kernel_average_force_equals_a_numpy_integrator_over_fast_derivatives():
    """The kernel (stage by stage over the batch, its own inlined point function) against a
    second implementation: NumPy arithmetic around ``fast.derivatives`` (the reference point
    function), the same operations in the same order, so the same numbers bit for bit; also
    the step-averaged force (``average = 1``) and the start values of every method."""
    from myomorph.muscles.fast import derivatives

    P = stack_params([mus01(), mus01(F_max=700.0, l_opt=0.06, l_SEE0=0.2, dF_SEE0=280.0)])
    act = ActivationParams()
    rng = np.random.default_rng(1)
    m, dt = 300, 1e-3
    L, DL = rng.uniform(0.2, 0.32, (m, 2)), rng.uniform(-1, 1, (m, 2))
    G, X, U = rng.uniform(0, 1, (m, 2)), rng.uniform(0.05, 0.12, (m, 2)), rng.uniform(0, 1, (m, 2))

    def point(l, g, x):
        return derivatives(l, DL, g, x, U, P, act)

    for code, n_sub in ((1, 3), (0, 5), (1, 1)):
        h = dt / n_sub
        g, x, fsum = G.copy(), X.copy(), np.zeros_like(G)
        for k in range(n_sub):
            k1g, k1x, F = point(L + DL * (k * h), g, x)
            if k == 0:
                v0, F0 = k1x, F
            if code == 0:
                g, x, fsum = g + h * k1g, x + h * k1x, fsum + F
            else:
                lm, le = L + DL * ((k + 0.5) * h), L + DL * ((k + 1.0) * h)
                k2g, k2x, F2 = point(lm, g + 0.5 * h * k1g, x + 0.5 * h * k1x)
                k3g, k3x, F3 = point(lm, g + 0.5 * h * k2g, x + 0.5 * h * k2x)
                k4g, k4x, F4 = point(le, g + h * k3g, x + h * k3x)
                fsum = fsum + (F + 2.0 * F2 + 2.0 * F3 + F4) / 6.0
                g = g + h / 6.0 * (k1g + 2.0 * k2g + 2.0 * k3g + k4g)
                x = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            g = np.clip(g, act.gamma_min, act.gamma_max)
        S, W = np.zeros((2, 2, m, 2)), np.zeros((7, m, 2))
        S[1, 0], S[1, 1], W[0], W[1], W[2] = G, X, U, L, DL
        hk.step_kernel(S, W, 1, dt, n_sub, code, 0, 1, pack_params(P), pack_activation(act))
        np.testing.assert_array_equal(S[0, 0], g)
        np.testing.assert_array_equal(S[0, 1], x)
        np.testing.assert_array_equal(W[3], F0)
        np.testing.assert_array_equal(W[4], v0)
        np.testing.assert_allclose(W[5], ref.activation(G, X, P, act), rtol=1e-14)  # NumPy orders ops its own way
        np.testing.assert_array_equal(W[6], fsum / n_sub)
        assert np.abs(W[6] - W[3]).max() > 1e-3  # the average is not the start force


# --- item 2: physics step and integrators ---------------------------------------------------------
def test_halving_the_physics_step():
    """1 ms -> 0.5 ms (same stimulation timing) moves the 0.9 s reach by < 1e-3 rad.

    Measured: 3.3e-5 rad (MuJoCo RK4, muscle RK4 x3, step-averaged force); the excursion is
    1.41 rad (shoulder) and 1.59 rad (elbow). See hill.py for the alternatives measured.
    """
    u = reaching_pattern()
    env1 = make()
    assert env1.model.opt.timestep == 1e-3 and env1.frame_skip == 10
    assert env1.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert env1.morphology.n_substeps == 3 and env1.morphology.method == "rk4"
    q1, _ = run(env1, u)
    env2 = make(timestep=5e-4, frame_skip=20)
    assert env2.morphology.n_substeps == 2  # ceil(0.5 ms / DEFAULT_SUBSTEP)
    q2, _ = run(env2, u)
    assert q1[:, 0].max() > 1.2 and q1[:, 1].max() > 1.2  # a real reach, not a twitch
    assert np.abs(q1 - q2).max() < 1e-3
    assert DEFAULT_SUBSTEP <= 2.1 / 6.0e3  # RK4 stable at the stiffest rate measured (hill.py)


def test_zero_stimulation_settles_under_gravity_for_10_s():
    """Passive muscles (u = 0) hold the hanging arm: it swings toward the posture where gravity
    and the passive forces balance, the swing decays (weakly damped: joint damping 0.1 and the
    SDE at rest), nothing blows up; the env's divergence check stays active throughout."""
    env = make(qvel_noise=0.01)
    env.reset(seed=0)
    lo, hi = env.model.jnt_range.T
    speed = []
    for _ in range(1000):  # 10 s
        obs, _, term, _, info = env.step(np.zeros(6))
        assert not term and not info["diverged"]
        assert np.all((env.data.qpos > lo) & (env.data.qpos < hi))
        speed.append(np.abs(env.data.qvel).max())
    assert np.all(np.isfinite(obs))
    assert max(speed[-200:]) < 0.4 * max(speed[:200])  # the swing dies out
    assert np.all(info["actuator"]["activation"] < 0.006)
    assert np.all(info["actuator"]["force"] > -1e-9)  # muscles never push


# --- item 6: force balance ---------------------------------------------------------------------
def test_force_balance_at_every_step_of_a_coupled_simulation():
    morph = RecordingHillMuscle()
    env = make(morph)
    run(env, reaching_pattern())
    assert len(morph.log) > 900
    for l_mtc, dl_mtc, gamma, l_ce, force in morph.log:
        a = ref.activation(gamma, l_ce, morph.params, morph.act_params)
        r = ref.contraction(l_mtc, dl_mtc, a, l_ce, morph.params)
        assert not r.guarded.any()
        scale = morph.params.F_max
        np.testing.assert_allclose(r.F_SEE + r.F_SDE, r.F_CE + r.F_PEE, rtol=0, atol=1e-9 * scale.max())
        np.testing.assert_allclose(force, r.F_MTU, rtol=1e-10, atol=1e-9)  # the kernel's force


# --- item 3: ablations ---------------------------------------------------------------------------
def _states(n=4000, seed=1):
    rng = np.random.default_rng(seed)
    p = mus01(F_max=700.0, l_opt=0.26, l_SEE0=0.18, dF_SEE0=280.0)
    x = p.l_opt * rng.uniform(0.5, 1.5, n)
    L = x + p.l_SEE0 * rng.uniform(1.0, 1.06, n)
    return p, L, rng.uniform(-0.5, 0.5, n), rng.uniform(0.01, 1.0, n), x, rng.uniform(0, 1, n)


def _kernel(p, L, DL, G, X, U, flags):
    n = L.size
    S, W = np.zeros((2, 2, 1, n)), np.zeros((7, 1, n))
    S[0, 0, 0], S[0, 1, 0], W[0, 0], W[1, 0], W[2, 0] = G, X, U, L, DL
    P = np.ascontiguousarray(np.broadcast_to(pack_params(p), (n, pack_params(p).shape[1])))
    hk.step_kernel(S, W, 0, 1e-3, 1, 1, flags, 0, P, pack_activation(ActivationParams()))
    return W[4, 0], W[3, 0], W[5, 0], S[1, 0, 0]  # v, F, a, gamma after the step


def test_ablation_fl_sets_f_isom_to_one_and_nothing_else(monkeypatch):
    p, L, DL, G, X, U = _states()
    v, F, a, g = _kernel(p, L, DL, G, X, U, hk.ABLATE_FL)
    v0, F0, a0, g0 = _kernel(p, L, DL, G, X, U, 0)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(g, g0)  # activation dynamics untouched
    assert np.abs(F - F0).max() > 10.0
    monkeypatch.setattr(ref, "F_isom", lambda l_CE, params: np.ones_like(np.asarray(l_CE, dtype=float)))
    r = ref.contraction(L, DL, ref.activation(G, X, p), X, p)
    np.testing.assert_allclose(v, r.v, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(F, r.F_MTU, rtol=1e-9, atol=1e-9)
    at_opt = np.full(3, p.l_opt)  # where F_isom = 1 anyway, nothing changes
    s = (L[:3], DL[:3], G[:3], at_opt, U[:3])
    np.testing.assert_array_equal(_kernel(p, *s, hk.ABLATE_FL)[1], _kernel(p, *s, 0)[1])


def test_ablation_fv_makes_the_ce_force_velocity_independent():
    p, L, DL, G, X, U = _states()
    v, F, a, g = _kernel(p, L, DL, G, X, U, hk.ABLATE_FV)
    _, _, a0, g0 = _kernel(p, L, DL, G, X, U, 0)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(g, g0)
    f_ce = p.F_max * a * ref.F_isom(X, p)  # isometric at every v
    f_pee, f_see = ref.F_PEE(X, p), ref.F_SEE(L, X, p)
    f_sde = ref.F_SDE(DL, v, f_ce, f_pee, p)
    np.testing.assert_allclose(f_see + f_sde, f_ce + f_pee, rtol=0, atol=1e-9 * p.F_max)  # balance holds
    np.testing.assert_allclose(F, f_ce + f_pee, rtol=1e-9, atol=1e-9)
    # at a static equilibrium (v = 0) the force-velocity relation has no say: same as the full model
    x_eq = equilibrium_state(L[:5], G[:5], p)[1]
    s = (L[:5], np.zeros(5), G[:5], x_eq, U[:5])
    np.testing.assert_allclose(_kernel(p, *s, hk.ABLATE_FV)[1], _kernel(p, *s, 0)[1], rtol=1e-9)


def test_ablation_activation_uses_the_stimulation_directly():
    p, L, DL, G, X, U = _states()
    v, F, a, g = _kernel(p, L, DL, G, X, U, hk.ABLATE_ACT)
    _, _, _, g0 = _kernel(p, L, DL, G, X, U, 0)
    np.testing.assert_allclose(a, np.clip(U, 0.005, 1.0))
    np.testing.assert_array_equal(g, g0)
    r = ref.contraction(L, DL, np.clip(U, 0.005, 1.0), X, p)  # everything else is the full model
    np.testing.assert_allclose(v, r.v, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(F, r.F_MTU, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("ablate", [("fl",), ("fv",), ("activation",)])
def test_each_ablation_runs_and_changes_the_movement(ablate):
    u = reaching_pattern(40)
    q0, _ = run(make(), u)
    q, infos = run(make(HillMuscle(ablate=ablate)), u)
    assert np.abs(q - q0).max() > 1e-2
    if ablate == ("activation",):  # a follows u at once
        np.testing.assert_allclose(infos[0]["actuator"]["activation"], u[0].clip(0.005))


def test_constant_lever_arms():
    u = reaching_pattern()
    start = HillMuscle(coupling="start", constant_lever_arms=True)
    env = make(start)
    env.reset(seed=0)
    env_var = make(HillMuscle(coupling="start"))
    env_var.reset(seed=0)
    # at the initial posture both transmissions apply the same joint torque
    np.testing.assert_allclose(env.data.qfrc_actuator, env_var.data.qfrc_actuator, rtol=1e-12)
    R0 = start._R0[0].copy()
    tid = [env.model.tendon(t).id for t in NAMES]
    np.testing.assert_array_equal(R0, tendon_jacobian(env.model, env.data, tid, [0, 1]))
    q, infos = run(env, u)
    for info in infos:  # tau = -R0^T F at every posture
        torque = -R0.T @ info["actuator"]["force"]
        np.testing.assert_allclose(info["actuator"]["joint_torque"], torque, rtol=1e-12, atol=1e-12)
    # the MTC length is l0 + R0 (q - q0), not MuJoCo's tendon length
    np.testing.assert_allclose(start._W[1, 0], start._l0[0] + R0 @ (q[-1] - start._q0[0]), rtol=1e-14)
    q_var, _ = run(env_var, u)
    assert np.abs(q - q_var).max() > 1e-2  # the moment arms change over this reach
    assert np.abs(q[:3] - q_var[:3]).max() < 1e-4  # but not at the start


# --- state, pickling, registry ---------------------------------------------------------------
@pytest.mark.parametrize("kwargs", [{}, {"constant_lever_arms": True}])
def test_pickle_mid_episode_continues_identically(kwargs):
    env = make(HillMuscle(**kwargs), qvel_noise=0.01)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(15):
        env.step(rng.uniform(0, 1, 6))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(15):
        a = rng.uniform(0, 1, 6)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    state = env.morphology.get_state()
    env.morphology.set_state(state)
    np.testing.assert_array_equal(env.morphology.get_state(), state)
    with pytest.raises(ValueError, match="shape"):
        env.morphology.set_state(state[:-1])


def test_gymnasium_conformance():
    from gymnasium.utils.env_checker import check_env

    check_env(make(qvel_noise=0.01), skip_render_check=True)


def test_step_averaged_force_is_close_to_the_start_force():
    env = make()
    env.reset(seed=0)
    for u in reaching_pattern(20):
        env.step(u)
    env.morphology.update_forces(env.model, env.data)
    applied, start = -env.data.ctrl, env.morphology._W[3, 0]
    assert not np.array_equal(applied, start)  # averaged over the coming step
    np.testing.assert_allclose(applied, start, rtol=0.05, atol=1.0)
    np.testing.assert_array_equal(applied, env.morphology._W[6, 0])


@pytest.mark.slow
def test_three_substeps_are_converged_on_random_stimulation():
    """The substep choice of hill.py: 36 random 3 s episodes, 3 substeps per 1 ms step against 8."""
    from myomorph.envs.hill_batch import HillBatch

    rng = np.random.default_rng(5)
    pop, steps = 36, 300
    u, cur = np.empty((pop, steps, 6)), rng.uniform(0, 1, (pop, 6)) ** 2
    for k in range(steps):
        new = rng.uniform(0, 1, (pop, 6)) ** 2
        new[rng.uniform(size=pop) < 0.3] = 0.0
        cur = np.where(rng.uniform(size=(pop, 1)) < 0.08, new, cur)
        u[:, k] = cur
    runs = {ns: HillBatch(make(HillMuscle(n_substeps=ns))) for ns in (3, 8)}
    out = {ns: (b.simulate(u), b.muscle_force.copy()) for ns, b in runs.items()}
    assert not out[3][0].diverged.any() and not out[8][0].diverged.any()
    assert np.abs(out[3][0].qpos - out[8][0].qpos).max() < 2e-4
    assert np.abs(out[3][1] - out[8][1]).max() < 0.1


# --- on ArmHill (models/arm_hill.py: Euler in its MJCF, short wide-range tendons) ---------------
def _arm_hill_env(**kwargs):
    from myomorph.models import arm_hill
    from myomorph.tasks import SmoothReach

    return MorphologyEnv(arm_hill(), HillMuscle(), SmoothReach(), **kwargs)


def test_arm_hill_default_parameters_use_the_tendon_share_cap():
    from myomorph.morphologies.hill import TENDON_SHARE

    env = _arm_hill_env()
    for row, name in zip(env.morphology.parameter_table(), NAMES):
        pcsa, r_lo, r_hi = MUSCLE_TABLE[name]
        mid, c = 0.5 * (row["L_min"] + row["L_max"]), 0.5 * (r_lo + r_hi)
        assert row["l_SEE0"] == pytest.approx(TENDON_SHARE * mid)  # capped: excursion too wide
        assert (mid - row["l_SEE0"]) / row["l_opt"] == pytest.approx(c)  # centred on the range
        assert row["l_opt"] / row["l_SEE0"] <= 1.5 / c + 1e-9


def test_arm_hill_zero_stimulation_and_halving_with_rk4():
    """ArmHill with u = 0 comes to rest (passive flexors lift it to about (0.59, 0.45) rad). The
    halving criterion needs MuJoCo's RK4 there (its MJCF uses it): with Euler the 0.9 s reach moves by
    5.5e-3 rad when the step is halved, with RK4 by 7e-5 rad."""
    env = _arm_hill_env()
    env.reset(seed=0)
    for _ in range(800):
        assert not env.step(np.zeros(6))[4]["diverged"]
    assert np.abs(env.data.qvel[:2]).max() < 0.05
    qs = []
    for dt in (1e-3, 5e-4):
        env = _arm_hill_env(timestep=dt, frame_skip=int(round(0.01 / dt)))
        env.model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        qs.append(run(env, reaching_pattern())[0][:, :2])
    assert qs[0].max() > 1.5
    assert np.abs(qs[0] - qs[1]).max() < 1e-3
