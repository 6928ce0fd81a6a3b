"""The MuJoCo-style muscle: curves, native vs reference, activation dynamics, ablations."""

import mujoco
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.morphologies import MuscleParams, ReferenceMuscle, muscle_forces
from myomorph.morphologies.curves import force_length, force_passive, force_velocity


def test_engine_curves_equal_mujoco_functions(rng):
    L = rng.uniform(0.2, 2.2, 5000)
    V = rng.uniform(-1.6, 1.2, 5000)
    prm = np.array([0.75, 1.05, 295.0, 200.0, 0.5, 1.6, 1.5, 1.3, 1.2])
    lr = np.array([0.0, 0.3])  # L0 = 1: length = L - 0.75, velocity = V * vmax
    gain = np.array([mujoco.mju_muscleGain(l - 0.75, v * 1.5, lr, 1.0, prm) for l, v in zip(L, V)])
    bias = np.array([mujoco.mju_muscleBias(l - 0.75, lr, 1.0, prm) for l in L])
    np.testing.assert_allclose(-295.0 * force_length(L) * force_velocity(V), gain, rtol=0, atol=1e-9)
    np.testing.assert_allclose(-295.0 * force_passive(L), bias, rtol=0, atol=1e-9)


def test_flv_curves_differ_from_engine_where_documented():
    L = np.array([0.6, 0.8, 1.0, 1.2, 1.5])
    fl_e, fl_f = force_length(L), force_length(L, curves="flv")
    assert fl_f[1] > fl_e[1]  # the second bump below the optimum
    assert fl_f[2] == pytest.approx(fl_e[2]) == pytest.approx(1.0)
    b = 0.5 * (1 + 1.6)
    assert force_passive(np.array([b]), curves="flv")[0] == pytest.approx(0.25 * 1.3)
    assert force_passive(np.array([b]))[0] == pytest.approx(0.5 * 1.3)


def _random_state(env, rng):
    m, d = env.model, env.data
    d.qpos[:] = rng.uniform(-2.0, 2.0, m.nq)
    d.qvel[:] = rng.uniform(-6.0, 6.0, m.nv)


def test_native_equals_reference_over_random_states(rng):
    native = make_env("ArmReachPrecise", "muscle")
    ref = make_env("ArmReachPrecise", "muscle", morphology_kwargs={"implementation": "reference"})
    native.reset(seed=0)
    ref.reset(seed=0)
    for _ in range(500):
        _random_state(native, rng)
        act = rng.uniform(0, 1, 4)
        ref.data.qpos[:], ref.data.qvel[:] = native.data.qpos, native.data.qvel
        native.data.act[:] = act
        ref.morphology.set_activation(act)
        native._forward()
        ref._forward()
        a = native.actuator_state()
        b = ref.actuator_state()
        for key in ("joint_torque", "activation", "length", "velocity", "force"):
            np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
        np.testing.assert_allclose(native.data.qacc, ref.data.qacc, rtol=1e-9, atol=1e-9)


def test_native_and_reference_trajectories_agree(rng):
    native = make_env("ArmReachPrecise", "muscle")
    ref = make_env("ArmReachPrecise", "muscle", morphology_kwargs={"implementation": "reference"})
    o1, _ = native.reset(seed=3)
    o2, _ = ref.reset(seed=3)
    np.testing.assert_allclose(o1, o2, atol=1e-12)
    for _ in range(300):
        u = rng.uniform(0, 1, 4)
        o1, r1, *_ = native.step(u)
        o2, r2, *_ = ref.step(u)
    np.testing.assert_allclose(o1, o2, rtol=1e-9, atol=1e-9)
    assert r1 == pytest.approx(r2, abs=1e-9)


def test_reference_force_equals_mujoco_muscle_functions(rng):
    p = MuscleParams()
    m, lref = p.geometry()
    prm = np.array([p.l_min, p.l_max, p.f_max, 200.0, p.fl_lmin, p.fl_lmax, p.vmax, p.fpmax, p.fvmax])
    for _ in range(300):
        q, dq, a = rng.uniform(-2, 2), rng.uniform(-8, 8), rng.uniform(0, 1)
        out = muscle_forces(np.full(2, q), np.full(2, dq), np.full(2, a), m, lref, p)
        for i in range(2):
            lr = np.array([p.l_min - lref[i], p.l_max - lref[i]])
            gain = mujoco.mju_muscleGain(m[i] * q, m[i] * dq, lr, 1.0, prm)
            bias = mujoco.mju_muscleBias(m[i] * q, lr, 1.0, prm)
            assert out["force"][i] == pytest.approx(-(gain * a + bias), abs=1e-9)


def test_paper_geometry_maps_phi_range_to_length_range():
    p = MuscleParams(eps=1e-12)
    m, lref = p.geometry()
    l_at = lambda phi: m * phi + lref  # noqa: E731
    np.testing.assert_allclose(l_at(p.phi_min), [p.l_min, p.l_max], atol=1e-9)
    np.testing.assert_allclose(l_at(p.phi_max), [p.l_max, p.l_min], atol=1e-9)
    assert p.f_max * abs(MuscleParams().geometry()[0][0]) == pytest.approx(28.2, abs=0.1)


@pytest.mark.parametrize("implementation", ["native", "reference"])
def test_activation_step_response_matches_closed_form(implementation):
    env = make_env("ArmReachPrecise", "muscle", morphology_kwargs={"implementation": implementation})
    env.reset(seed=0)
    dt, dt_a = env.model.opt.timestep, env.morphology.params.dt_a
    for k in range(1, 11):
        env.step(np.ones(4))
        a = env.actuator_state()["activation"]
        np.testing.assert_allclose(a, 1 - (1 - dt / dt_a) ** (2 * k), atol=1e-12)


def test_ablations_change_the_force_as_described(rng):
    p = MuscleParams()
    m, lref = p.geometry()
    q, dq, a = np.full(2, 0.7), np.full(2, -1.5), np.full(2, 0.6)
    full = muscle_forces(q, dq, a, m, lref, p)["force"]
    no_fl = muscle_forces(q, dq, a, m, lref, p, ablate=("fl",))["force"]
    no_fv = muscle_forces(q, dq, a, m, lref, p, ablate=("fv",))["force"]
    length = m * q + lref
    V = m * dq / p.vmax
    fp = force_passive(length)
    np.testing.assert_allclose(no_fl, p.f_max * (force_velocity(V) * a + fp))
    np.testing.assert_allclose(no_fv, p.f_max * (force_length(length) * a + fp))
    assert not np.allclose(full, no_fl) and not np.allclose(full, no_fv)


def test_no_activation_dynamics_applies_stimulation_at_once():
    env = make_env(
        "ArmReachPrecise", "muscle", morphology_kwargs={"implementation": "reference", "ablate": ["activation"]}
    )
    env.reset(seed=0)
    u = np.array([0.2, 0.9, 0.4, 0.1])
    env.step(u)
    np.testing.assert_allclose(env.actuator_state()["activation"], u)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"f_max": -1.0}, "f_max"),
        ({"f_max": 0.0}, "f_max"),
        ({"dt_a": 0.0}, "dt_a"),
        ({"vmax": -0.5}, "vmax"),
        ({"phi_min": 1.0, "phi_max": -1.0}, "phi_max"),
        ({"bogus": 1}, "bogus"),
    ],
)
def test_bad_muscle_parameters_are_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        make_env("ArmReachPrecise", "muscle", morphology_kwargs=kwargs)


def test_bad_reference_switches_are_named():
    with pytest.raises(ValueError, match="curves"):
        ReferenceMuscle(curves="weird")
    with pytest.raises(ValueError, match="ablation"):
        ReferenceMuscle(ablate=("fl", "tendon"))


@pytest.mark.parametrize("env_id", ["myomorph/ArmReachPrecise-muscle-v0", "myomorph/BipedHop-muscle-v0"])
def test_native_observation_is_its_formula_bit_for_bit(env_id):
    """The native muscle's observation block is l_i = actuator_length + l_ref_i, velocity,
    F_i = -actuator_force and activation, read from MuJoCo's data (the computation before
    observe wrote into kept buffers), bit for bit; earlier observations stay as they were."""
    import gymnasium as gym

    env = gym.make(env_id)
    inner = env.unwrapped
    morph, m, d = inner.morphology, inner.model, inner.data
    ids = [m.actuator(n).id for n in morph.actuator_names()]
    joints = [m.joint(j) for j in inner.body.joints]
    qpos_adr, dof_adr = [j.qposadr[0] for j in joints], [j.dofadr[0] for j in joints]
    block = inner._morph_slice

    def expected():
        parts = [d.qpos[qpos_adr], d.qvel[dof_adr]]
        parts += [d.actuator_length[ids] + morph.l_ref, d.actuator_velocity[ids].copy()]
        parts += [-d.actuator_force[ids], d.act[m.actuator_actadr[ids]]]
        return np.concatenate(parts)

    obs, _ = env.reset(seed=4)
    kept = [(obs, obs.copy())]
    assert obs[: block.stop].tobytes() == expected().tobytes()
    actions = np.random.default_rng(1).uniform(0, 1, (60, *env.action_space.shape))
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(a)
        assert obs[: block.stop].tobytes() == expected().tobytes()
        kept.append((obs, obs.copy()))
        if terminated or truncated:
            break
    assert all(o.tobytes() == c.tobytes() for o, c in kept)  # fresh memory every step
    assert len({id(o) for o, _ in kept}) == len(kept)
