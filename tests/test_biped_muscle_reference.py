"""The Biped's muscle pair as released (REFERENCE §7): geometry numbers, and the pure-NumPy
reference (tests/biped_muscle_reference.py) against MuJoCo's own muscle actuator."""

import mujoco
import pytest

import biped_muscle_reference as ref


def test_released_geometry_numbers():
    m, lref = ref.geometry()
    assert m == pytest.approx([0.095829, -0.095890], abs=5e-7)
    assert lref == pytest.approx([0.900452, 0.900548], abs=5e-7)
    assert ref.F_MAX * m[0] == pytest.approx(479.1, abs=0.1)  # ~ the torque variant's 600 N m scale
    # the paper-text geometry (eps only in the denominator) differs in the 4th digit
    m_text, _ = ref.geometry(eps_numerator=False)
    assert m_text[0] == pytest.approx(0.3 / 3.141, abs=1e-12) and abs(m_text[0] - m[0]) > 3e-4
    # the pair spans l_min..l_max over the joint range (up to the eps)
    assert m[0] * ref.PHI_MIN + lref[0] == pytest.approx(ref.L_MIN, abs=1e-12)
    assert m[1] * ref.PHI_MAX + lref[1] == pytest.approx(ref.L_MIN, abs=1e-12)
    assert m[0] * ref.PHI_MAX + lref[0] == pytest.approx(ref.L_MAX, abs=2e-3)


def _one_joint_pair():
    """A single hinge with MuJoCo's muscle gain and bias as REFERENCE §1 maps the pair onto it."""
    spec = mujoco.MjSpec.from_string("""
    <mujoco><option gravity="0 0 0"/><worldbody><body>
      <joint name="j" type="hinge" axis="0 1 0"/><geom type="capsule" size="0.05 0.2" mass="1"/>
    </body></worldbody></mujoco>""")
    m, lref = ref.geometry()
    prm = [ref.L_MIN, ref.L_MAX, ref.F_MAX, 200.0, ref.LMIN, ref.LMAX, ref.VMAX, ref.FPMAX, ref.FVMAX, 0.0]
    for i in range(2):
        act = spec.add_actuator()
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.target = "j"
        act.gear = [m[i], 0, 0, 0, 0, 0]
        act.dyntype = mujoco.mjtDyn.mjDYN_FILTER
        act.dynprm = [0.01] + [0.0] * 9
        act.gaintype, act.biastype = mujoco.mjtGain.mjGAIN_MUSCLE, mujoco.mjtBias.mjBIAS_MUSCLE
        act.gainprm, act.biasprm = prm, prm
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [0.0, 1.0]
        act.lengthrange = [ref.L_MIN - lref[i], ref.L_MAX - lref[i]]
    return spec.compile()


def test_reference_pair_equals_mujocos_muscle_actuator(rng):
    model = _one_joint_pair()
    data = mujoco.MjData(model)
    for _ in range(200):
        q, dq = rng.uniform(-1.6, 1.6), rng.uniform(-12.0, 12.0)
        act = rng.uniform(0, 1, 2)
        data.qpos[0], data.qvel[0], data.act[:] = q, dq, act
        mujoco.mj_forward(model, data)
        out = ref.pair(q, dq, act)
        assert data.qfrc_actuator[0] == pytest.approx(out["torque"], abs=1e-9)
        assert -data.actuator_force == pytest.approx(out["force"], abs=1e-9)


def test_registered_muscle_biped_equals_the_reference(rng):
    """myomorph/BipedHop-muscle-v0 (native MuJoCo actuators) = the NumPy reference to 1e-9 N m."""
    import gymnasium as gym

    import myomorph  # noqa: F401  (registers the envs)

    env = gym.make("myomorph/BipedHop-muscle-v0").unwrapped
    env.reset(seed=0)
    model, data = env.model, env.data
    assert model.na == 14 and env.action_space.shape == (8,)  # the left leg copies the right
    for _ in range(50):
        act = rng.uniform(0, 1, model.na)
        for joint in env.body.joints:
            j = model.joint(joint)
            data.qpos[j.qposadr[0]] = rng.uniform(*j.range)
            data.qvel[j.dofadr[0]] = rng.uniform(-8, 8)
        data.act[:] = act
        mujoco.mj_forward(model, data)
        for i, joint in enumerate(env.body.joints):
            j = model.joint(joint)
            out = ref.pair(data.qpos[j.qposadr[0]], data.qvel[j.dofadr[0]], act[2 * i : 2 * i + 2])
            assert data.qfrc_actuator[j.dofadr[0]] == pytest.approx(out["torque"], abs=1e-9)
