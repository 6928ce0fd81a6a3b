"""Bodies with a floating root, a controlled subset of hinges, per-joint muscles, symmetric commands."""

import numpy as np
import pytest

from myomorph.envs.base import MorphologyEnv
from myomorph.models import BodyModel
from myomorph.morphologies import MuscleParams, make_morphology
from myomorph.tasks import Task
from myomorph.tasks.base import StepResult

# A free-floating torso with two legs (hip, knee each) and a passive, uncontrolled tail hinge.
XML = """
<mujoco>
  <option timestep="0.002" gravity="0 0 0"/>
  <worldbody>
    <body name="torso" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.15 0.1" mass="10"/>
      <body name="tail" pos="-0.1 0 0"><joint name="tail" axis="0 1 0" damping="1"/>
        <geom type="capsule" fromto="0 0 0 -0.2 0 0" size="0.02" mass="0.5"/></body>
      <body name="thigh_r" pos="0 -0.1 -0.1"><joint name="hip_r" axis="0 1 0" range="-1.5 1.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04" mass="3"/>
        <body name="shank_r" pos="0 0 -0.4"><joint name="knee_r" axis="0 1 0" range="-2 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03" mass="2"/></body></body>
      <body name="thigh_l" pos="0 0.1 -0.1"><joint name="hip_l" axis="0 1 0" range="-1.5 1.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04" mass="3"/>
        <body name="shank_l" pos="0 0 -0.4"><joint name="knee_l" axis="0 1 0" range="-2 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03" mass="2"/></body></body>
    </body>
  </worldbody>
</mujoco>
"""
JOINTS = ("hip_r", "knee_r", "hip_l", "knee_l")
MIRROR = {"hip_l": "hip_r", "knee_l": "knee_r"}


class Idle(Task):
    """Nothing to do: zero reward, never terminates."""

    def bind(self, model, body):
        pass

    def reset(self, model, data, rng):
        pass

    def obs_terms(self):
        return []

    def observe(self, model, data):
        return []

    def evaluate(self, model, data, control):
        return StepResult(0.0, {})


@pytest.fixture
def body(tmp_path):
    path = tmp_path / "walker.xml"
    path.write_text(XML)
    return BodyModel(xml_path=path, joints=JOINTS, frame_skip=5, mirror=MIRROR)


@pytest.mark.parametrize("name", ["torque", "pd", "lowpass-fast", "muscle"])
def test_morphologies_bind_only_to_the_controlled_hinges(body, name):
    kwargs = {"kp": 100.0, "kd": 10.0} if name == "pd" else {}
    kwargs.update({"tau_max": 50.0} if name != "muscle" else {})
    env = MorphologyEnv(body, name, Idle(), morphology_kwargs=kwargs or None)
    obs, _ = env.reset(seed=0)
    n = 2 * len(JOINTS) if name == "muscle" else len(JOINTS)
    assert env.action_space.shape == (n,)
    assert env.model.nu == n  # nothing on the root or the tail
    assert obs[:4] == pytest.approx(np.zeros(4))  # joint_position of the controlled joints only
    env.step(env.action_space.sample())


def test_mirror_must_name_controlled_elements(tmp_path):
    with pytest.raises(ValueError, match="tail"):
        BodyModel(xml_path=tmp_path / "x.xml", joints=JOINTS, mirror={"tail": "hip_r"})


@pytest.mark.parametrize("name, per_joint", [("torque", 1), ("muscle", 2)])
def test_symmetric_commands_drive_left_with_right(body, name, per_joint):
    kwargs = {"tau_max": 50.0} if name == "torque" else {}
    env = MorphologyEnv(body, make_morphology(name, symmetric=True, **kwargs), Idle())
    env.reset(seed=0)
    assert env.action_space.shape == (2 * per_joint,)  # the right leg only
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    action = rng.uniform(low, high)
    env.step(action)
    ids = {
        j: [env.model.actuator(n).id for n in env.morphology.actuator_names() if n.startswith(j + "_")] for j in JOINTS
    }
    for left, right in MIRROR.items():
        np.testing.assert_array_equal(env.data.ctrl[ids[left]], env.data.ctrl[ids[right]])
    np.testing.assert_array_equal(env.data.ctrl[ids["hip_r"] + ids["knee_r"]], action)
    # a mirrored pose stays mirrored: both legs move alike from rest without gravity
    for _ in range(20):
        env.step(action)
    q = env.data.qpos
    adr = {j: env.model.joint(j).qposadr[0] for j in JOINTS}
    assert q[adr["hip_l"]] == pytest.approx(q[adr["hip_r"]], abs=1e-9)
    assert q[adr["knee_l"]] == pytest.approx(q[adr["knee_r"]], abs=1e-9)


def test_symmetric_needs_a_mirrored_body(tmp_path, body):
    plain = BodyModel(xml_path=body.xml_path, joints=JOINTS)
    with pytest.raises(ValueError, match="mirror"):
        MorphologyEnv(plain, make_morphology("torque", symmetric=True, tau_max=1.0), Idle())


def test_per_joint_muscle_native_equals_reference_over_random_states(body):
    kwargs = dict(
        per_joint={"hip_r": {"f_max": 4000.0, "vmax": 1.0}, "knee_l": {"phi_min": -2.0, "phi_max": 0.0}},
        f_max=5000.0,
        vmax=0.8,
        eps_numerator=True,
    )
    native = MorphologyEnv(body, make_morphology("muscle", **kwargs), Idle())
    ref = MorphologyEnv(body, make_morphology("muscle", implementation="reference", **kwargs), Idle())
    native.reset(seed=0)
    ref.reset(seed=0)
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(-1.5, 1.5, native.model.nq)
        dq = rng.uniform(-6.0, 6.0, native.model.nv)
        act = rng.uniform(0.0, 1.0, 8)
        for env in (native, ref):
            env.data.qpos[:], env.data.qvel[:] = q, dq
        native.data.act[:] = act
        ref.morphology.set_activation(act)
        native._forward()
        ref._forward()
        a, b = native.actuator_state(), ref.actuator_state()
        for key in ("joint_torque", "length", "velocity", "force"):
            np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
    # the per-joint values reached the right muscles
    m = native.morphology
    assert list(m.f_max) == [4000.0, 4000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0]
    assert list(m.vmax[:4]) == [1.0, 1.0, 0.8, 0.8]


def test_released_biped_geometry_with_eps_in_the_numerator():
    # REFERENCE.md section 7: m = +0.095829 / -0.095890, l_ref 0.900452 / 0.900548
    p = MuscleParams(phi_min=-1.57, phi_max=1.57, eps=0.001, eps_numerator=True)
    (m1, m2), (l1, l2) = p.geometry()
    assert (m1, m2) == (pytest.approx(0.095829, abs=5e-7), pytest.approx(-0.095890, abs=5e-7))
    assert (l1, l2) == (pytest.approx(0.900452, abs=5e-7), pytest.approx(0.900548, abs=5e-7))
    assert 5000.0 * m1 == pytest.approx(479.1, abs=0.1)


def test_per_joint_rejects_unknown_joints_and_fields(body):
    with pytest.raises(ValueError, match="dt_a"):
        make_morphology("muscle", per_joint={"hip_r": {"dt_a": 0.02}})
    with pytest.raises(ValueError, match="ankle"):
        MorphologyEnv(body, make_morphology("muscle", per_joint={"ankle": {"f_max": 1.0}}), Idle())
    with pytest.raises(ValueError, match="f_max"):
        make_morphology("muscle", per_joint={"hip_r": {"f_max": -1.0}})


def test_actearly_native_equals_reference_trajectory(tmp_path):
    # Euler integration: MuJoCo's actearly force uses a + dt/dt_a (u - a), as the reference does
    path = tmp_path / "euler.xml"
    path.write_text(XML.replace('timestep="0.002"', 'timestep="0.002" integrator="Euler"'))
    body = BodyModel(xml_path=path, joints=JOINTS, frame_skip=5)
    native = MorphologyEnv(body, make_morphology("muscle", actearly=True), Idle())
    ref = MorphologyEnv(body, make_morphology("muscle", implementation="reference", actearly=True), Idle())
    late = MorphologyEnv(body, make_morphology("muscle"), Idle())
    for env in (native, ref, late):
        env.reset(seed=0)
    rng = np.random.default_rng(5)
    for _ in range(30):
        u = rng.uniform(0, 1, 8)
        for env in (native, ref, late):
            env.step(u)
    np.testing.assert_allclose(native.data.qpos, ref.data.qpos, rtol=0, atol=1e-7)
    assert np.abs(native.data.qpos - late.data.qpos).max() > 1e-6  # the switch changes something
