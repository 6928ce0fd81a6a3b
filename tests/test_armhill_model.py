"""ArmHill body model: segments, tendon moment arms and lengths, sensors, rollout sampling, ball."""

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from myomorph.health import disable_autoreset
from myomorph.models import arm_hill
from myomorph.models.arm_hill import (
    BALL_RADIUS,
    BALL_START,
    HAND_RADIUS,
    I1,
    I2,
    L1,
    L2,
    M1,
    M2,
    PUBLISHED_MOMENT_ARMS,
    SENSORS,
    TENDON_LENGTH_RANGE,
    TENDONS,
    gravity_torque,
    hand_ball_contacts,
    hand_position,
    moment_arms,
    remove_ball,
    sensor_samples,
    sensor_slices,
    state_samples,
)

FS = 10


@pytest.fixture(scope="module")
def scene():
    model = arm_hill().spec().compile()
    return model, mujoco.MjData(model)


def _torque_model():
    """ArmHill with two 30 N m joint motors (ctrl in [-1, 1]), autoreset off."""
    spec = arm_hill().spec()
    for joint in ("shoulder", "elbow"):
        act = spec.add_actuator()
        act.name, act.trntype, act.target = joint, mujoco.mjtTrn.mjTRN_JOINT, joint
        act.gear = [30.0, 0, 0, 0, 0, 0]
        act.ctrllimited, act.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [-1.0, 1.0]
    model = spec.compile()
    disable_autoreset(model)
    return model


def _at(model, data, q):
    mujoco.mj_resetData(model, data)
    data.qpos[:2] = q
    mujoco.mj_forward(model, data)


def test_body_model_and_segments(scene):
    model, data = scene
    body = arm_hill()
    assert body.joints == ("shoulder", "elbow") and body.tendons == TENDONS and body.frame_skip == FS
    assert model.opt.timestep == 0.001
    np.testing.assert_array_equal(model.opt.gravity, [9.81, 0, 0])
    for name, mass, inertia, com in (("upper_arm", M1, I1, L1 / 2), ("forearm", M2, I2, L2 / 2)):
        b = model.body(name)
        assert b.mass[0] == pytest.approx(mass) and b.inertia[2] == pytest.approx(inertia)
        assert b.ipos[0] == pytest.approx(com)
    _at(model, data, [0.0, 0.0])
    np.testing.assert_allclose(data.site("hand").xpos, [L1 + L2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.degrees(model.jnt_range[:2]), [[-45, 150], [-10, 150]], atol=0.01)
    assert model.body("ball").mass[0] == pytest.approx(0.25)


def test_hand_kinematics_and_gravity_torque_match_mujoco(scene, rng):
    model, data = scene
    for q in rng.uniform(model.jnt_range[:2, 0], model.jnt_range[:2, 1], size=(10, 2)):
        _at(model, data, q)
        np.testing.assert_allclose(hand_position(q), data.site("hand").xpos, atol=1e-12)
        # qfrc_bias at rest is gravity (damping is passive, zero at rest)
        np.testing.assert_allclose(gravity_torque(q), data.qfrc_bias[:2], atol=1e-9)


def test_moment_arms_signs_sizes_and_finite_differences(scene):
    model, data = scene
    pub = np.array([PUBLISHED_MOMENT_ARMS[t] for t in TENDONS])
    grid = [np.linspace(*model.jnt_range[j], 9) for j in (0, 1)]
    h = 1e-6
    for a in grid[0]:
        for b in grid[1]:
            _at(model, data, [a, b])
            arms = moment_arms(model, data)
            length = data.ten_length.copy()
            nonzero = pub != 0
            assert np.all(np.abs(arms[~nonzero]) < 1e-12)  # mono-articular tendons do not act on the other joint
            assert np.all(np.sign(arms[nonzero]) == np.sign(pub[nonzero])), (a, b, arms)
            ratio = arms[nonzero] / pub[nonzero]
            assert np.all((ratio > 0.5) & (ratio < 1.3)), (a, b, ratio)
            for j in (0, 1):  # the moment arm is minus the length's derivative
                q = np.array([a, b])
                q[j] += h
                _at(model, data, q)
                fd = -(data.ten_length - length) / h
                np.testing.assert_allclose(fd, arms[:, j], atol=1e-5)
    # where a tendon lies on its cylinder the moment arm is the published value (BF and BE share
    # one shoulder cylinder of r 0.0387 m, the mean of their published 0.0386 and 0.0388)
    _at(model, data, [np.radians(45), np.radians(60)])
    np.testing.assert_allclose(moment_arms(model, data), pub, atol=1.1e-4)


def test_tendon_length_ranges_and_mujoco_lengthrange():
    model = arm_hill().spec().compile()
    data = mujoco.MjData(model)
    lo = np.array([TENDON_LENGTH_RANGE[t][0] for t in TENDONS])
    hi = np.array([TENDON_LENGTH_RANGE[t][1] for t in TENDONS])
    lengths = []
    for a in np.linspace(*model.jnt_range[0], 13):
        for b in np.linspace(*model.jnt_range[1], 13):
            _at(model, data, [a, b])
            lengths.append(data.ten_length.copy())
    lengths = np.array(lengths)
    assert np.all(lengths > lo) and np.all(lengths < hi)
    assert np.all(lengths.min(0) - lo < 0.01) and np.all(hi - lengths.max(0) < 0.01)
    # MuJoCo's own length-range computation (what a muscle actuator triggers) converges here
    spec = arm_hill().spec()
    for t in TENDONS:
        act = spec.add_actuator()
        act.name, act.trntype, act.target = t, mujoco.mjtTrn.mjTRN_TENDON, t
        act.set_to_muscle(tausmooth=0.0)
    lr = spec.compile().actuator_lengthrange
    np.testing.assert_allclose(lr[:, 0], lo, atol=2e-3)
    np.testing.assert_allclose(lr[:, 1], hi, atol=2e-3)


def test_sensors_in_order_and_values(scene, rng):
    model, data = scene
    assert [model.sensor(i).name for i in range(model.nsensor)] == list(SENSORS)
    sl = sensor_slices(model)
    assert [s.stop - s.start for s in sl.values()] == [1, 1, 1, 1, 3, 3, 3]
    mujoco.mj_resetData(model, data)
    data.qvel[:] = rng.normal(size=model.nv)
    mujoco.mj_forward(model, data)
    sd = data.sensordata
    ball = model.joint("ball")
    np.testing.assert_array_equal(sd[sl["shoulder_vel"]], data.qvel[0:1])
    np.testing.assert_allclose(sd[sl["ball_vel"]], data.qvel[ball.dofadr[0] : ball.dofadr[0] + 3], atol=1e-12)
    np.testing.assert_allclose(sd[sl["ball_pos"]], BALL_START, atol=1e-12)
    np.testing.assert_allclose(sd[sl["hand_pos"]], data.site("hand").xpos, atol=1e-12)


def test_remove_ball_keeps_the_other_sensors():
    spec = arm_hill().spec()
    remove_ball(spec)
    model = spec.compile()
    assert model.nq == 2 and model.nv == 2
    assert list(sensor_slices(model)) == ["shoulder_pos", "elbow_pos", "shoulder_vel", "elbow_vel", "hand_pos"]


def test_rollout_samples_match_stepping_and_each_other(rng):
    model = _torque_model()
    data = mujoco.MjData(model)
    T, B = 12, 3
    u = rng.uniform(-1, 1, size=(B, T, 2))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_resetData(model, data)
    mujoco.mj_getState(model, data, s0, spec)
    ctrl = np.repeat(u, FS, axis=1)
    state, sens = rollout.rollout(model, data, s0[None], np.concatenate([ctrl, ctrl[:, -1:]], axis=1))
    from_state = state_samples(model, state[:, : T * FS], FS)
    from_sens = sensor_samples(model, sens, FS)
    for key in ("q", "dq", "ball_vel", "ball_pos"):
        np.testing.assert_allclose(from_state[key], from_sens[key], atol=1e-12)
    np.testing.assert_allclose(from_state["hand_pos"], from_sens["hand_pos"], atol=1e-12)
    # the same controls stepped by hand, sampled after every control step
    for b in range(B):
        mujoco.mj_resetData(model, data)
        for k in range(T):
            data.ctrl[:] = u[b, k]
            mujoco.mj_step(model, data, nstep=FS)
            np.testing.assert_array_equal(from_state["q"][b, k], data.qpos[:2])
            np.testing.assert_array_equal(from_state["dq"][b, k], data.qvel[:2])
            assert from_state["time"][b, k] == data.time
    with pytest.raises(ValueError, match="one physics step more"):
        sensor_samples(model, sens[:, :-1], FS)
    with pytest.raises(ValueError, match="multiple"):
        state_samples(model, state, FS)


def _free_fall_error(model, data, bv):
    return float(np.abs(data.qvel[bv : bv + 3] - data.time * model.opt.gravity).max())


def test_still_arm_leaves_the_ball_in_free_fall():
    model = _torque_model()
    data = mujoco.MjData(model)
    bv = model.joint("ball").dofadr[0]
    shoulder = np.linalg.norm(np.array(BALL_START)[:2])
    assert shoulder > L1 + L2 + BALL_RADIUS + HAND_RADIUS  # starts out of reach
    for hold in ([0.0, 0.0], [np.radians(-40), np.radians(20)]):  # hanging; held still behind
        mujoco.mj_resetData(model, data)
        data.qpos[:2] = hold
        mujoco.mj_forward(model, data)
        data.ctrl[:] = gravity_torque(hold) / 30.0  # gravity compensated: the arm stays put
        for _ in range(1000):  # 1 s: the ball falls past the whole arm
            mujoco.mj_step(model, data)
            assert data.ncon == 0
            assert _free_fall_error(model, data, bv) < 1e-6
        np.testing.assert_allclose(data.qpos[:2], hold, atol=1e-6)
        assert data.qpos[model.joint("ball").qposadr[0]] > L1 + L2  # it fell below the hand


def test_a_swing_hits_the_ball():
    """Raise the arm into the ball's path, then pull back: the forearm meets the ball."""
    model = _torque_model()
    data = mujoco.MjData(model)
    bv = model.joint("ball").dofadr[0]
    mujoco.mj_resetData(model, data)
    contact_steps, free_before = 0, True
    while data.time < 0.7:
        data.ctrl[:] = [0.4, 0.0] if data.time < 0.35 else [-1.0, 0.0]
        mujoco.mj_step(model, data)
        n = hand_ball_contacts(model, data)
        if n == 0 and contact_steps == 0:
            free_before &= _free_fall_error(model, data, bv) < 1e-6
        contact_steps += n > 0
    assert free_before  # exact free fall until the first contact
    assert contact_steps > 0
    assert _free_fall_error(model, data, bv) > 1.0  # the hit changed the ball's velocity
