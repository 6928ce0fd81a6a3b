"""FullBody body model: mass, standing equilibrium, tendon moment arms, Hill table, squat targets."""

import importlib
import math

import mujoco
import numpy as np
import pytest

from myomorph.models import full_body
from myomorph.muscles import mus01

fb = importlib.import_module("myomorph.models.full_body")  # the module (the package exports the function)

SIDES = ("_r", "_l")


@pytest.fixture(scope="module")
def model():
    return full_body().spec().compile()


def _stand(model):
    data = mujoco.MjData(model)
    fb.stand_pose(model, data)
    mujoco.mj_forward(model, data)
    return data


def _locked(extra_spec=None):
    """The body with every controlled hinge held at 0 by stiff joint equality constraints."""
    spec = full_body().spec()
    for j in fb.JOINTS:
        eq = spec.add_equality()
        eq.type, eq.objtype, eq.name1 = mujoco.mjtEq.mjEQ_JOINT, mujoco.mjtObj.mjOBJ_JOINT, j
        eq.data[:5] = 0.0  # q_j = 0
        eq.solref = [0.002, 1.0]
    return spec.compile()


def _contact_spheres(model):
    return [
        g
        for g in range(model.ngeom)
        if model.geom_contype[g] and model.geom(g).name.startswith(("heel_", "ball_", "toe_"))
    ]


def _inside_convex_hull(points, p) -> bool:
    """Is p inside the convex hull of the 2D points? (Andrew's monotone chain, then side tests.)"""
    pts = sorted(map(tuple, np.round(points, 12)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq):
        out = []
        for q in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], q) <= 0:
                out.pop()
            out.append(q)
        return out[:-1]

    hull = chain(pts) + chain(reversed(pts))  # counter-clockwise
    return all(cross(hull[i], hull[(i + 1) % len(hull)], p) > 0 for i in range(len(hull)))


def test_convex_hull_helper():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    assert _inside_convex_hull(square, (0.2, 0.7)) and not _inside_convex_hull(square, (1.1, 0.5))


def test_body_model_names_and_dof(model):
    body = full_body()
    assert body.joints == ("ankle_r", "knee_r", "hip_r", "ankle_l", "knee_l", "hip_l", "lumbar", "cervical")
    assert len(body.tendons) == 20 and len(set(body.tendons)) == 20 and body.frame_skip == 10
    assert model.nv == 20 and model.njnt == 1 + 8 + 6  # free root + 8 controlled + 6 arm hinges
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and model.joint(0).name == "root"
    for j in fb.JOINTS + fb.ARM_JOINTS:
        assert model.joint(j).type[0] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_limited[model.joint(j).id]
    for j in fb.JOINTS:  # no springs, no damping on the controlled joints
        jid = model.joint(j).id
        assert model.jnt_stiffness[jid] == 0 and model.dof_damping[model.jnt_dofadr[jid]] == 0
    for t in body.tendons:
        assert model.tendon(t).id >= 0
    assert model.opt.timestep == 0.001 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -9.81])
    assert model.nu == 0 and model.ncam == 1 and model.cam("track").mode == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    for s in body.sites.values():
        assert model.site(s).id >= 0


def test_total_mass_and_segments(model):
    assert model.body_mass.sum() == pytest.approx(fb.TOTAL_MASS, abs=1e-3)
    assert 74.0 < model.body_mass.sum() < 76.0
    # the OpenSim segments are kept as they are; head + arms + trunk = the OpenSim torso
    for name, mass in (("pelvis", 11.777), ("femur_r", 9.3014), ("tibia_l", 3.7075), ("calcn_r", 1.25)):
        assert model.body(name).mass[0] == pytest.approx(mass)
    hat = sum(
        model.body(b).mass[0]
        for b in ("torso", "head", "upper_arm_r", "forearm_r", "hand_r", "upper_arm_l", "forearm_l", "hand_l")
    )
    assert hat == pytest.approx(34.2366, abs=1e-4)
    assert model.body("head").mass[0] == pytest.approx(0.0694 * fb.TOTAL_MASS, rel=1e-3)  # de Leva 1996


def test_standing_posture_feet_flat_and_com_over_the_support_polygon(model):
    data = _stand(model)
    spheres = _contact_spheres(model)
    assert len(spheres) == 10
    bottoms = [data.geom_xpos[g][2] - model.geom_size[g][0] for g in spheres]
    np.testing.assert_allclose(bottoms, -0.0014, atol=1e-9)  # every contact sphere on the floor (1.4 mm deep)
    com = data.subtree_com[0]
    assert com[2] == pytest.approx(0.969, abs=0.005)  # REFERENCE.md section 4: standing COM 0.969 m
    assert data.site("head").xpos[2] == pytest.approx(1.68, abs=0.005)
    assert data.site("pelvis").xpos[2] == pytest.approx(0.946 - 0.0014, abs=0.001)
    xy = np.array([data.geom_xpos[g][:2] for g in spheres])
    # the support polygon is the convex hull of the contact points: the COM lies inside it
    assert _inside_convex_hull(xy, com[:2])
    # and with a margin: at least 2 cm from the heel line, 10 cm from the toe line
    assert com[0] - xy[:, 0].min() > 0.02 and xy[:, 0].max() - com[0] > 0.10


def test_standing_equilibrium_with_the_controlled_joints_locked():
    model = _locked()
    data = mujoco.MjData(model)
    fb.stand_pose(model, data)
    mujoco.mj_forward(model, data)
    root0 = data.qpos[:7].copy()
    worst = 0.0
    for _ in range(1000):  # 1 s
        mujoco.mj_step(model, data)
        worst = max(worst, float(np.abs(data.qpos[:3] - root0[:3]).max()))
    rot = np.zeros(3)
    mujoco.mju_subQuat(rot, data.qpos[3:7], root0[3:7])
    assert worst < 5e-3  # the pelvis moves less than 5 mm (settling into the soft contacts)
    assert np.linalg.norm(rot) < 5e-3
    assert np.abs(data.qvel[:6]).max() < 0.01  # and it is at rest at the end
    assert data.ncon >= 8  # both feet on the floor


def test_the_passive_body_falls(model):
    """Without actuators the body cannot stand: documents how long it takes to fall."""
    data = _stand(model)
    z0 = data.subtree_com[0][2]
    t_drop = None
    for _ in range(1000):
        mujoco.mj_step(model, data)
        if t_drop is None and data.subtree_com[0][2] < z0 - 0.05:
            t_drop = data.time
    assert t_drop is not None and 0.1 < t_drop < 0.6  # measured: 0.31 s for a 5 cm drop of the COM
    assert data.subtree_com[0][2] < z0 - 0.3


def _moment_arms_at(model, data, q):
    fb.stand_pose(model, data)
    for j, v in q.items():
        data.qpos[model.joint(j).qposadr[0]] = v
    mujoco.mj_fwdPosition(model, data)
    return fb.moment_arms(model, data)


def _published(tendon):
    """Published moment arm of a tendon per controlled joint (0 where it does not cross)."""
    kind, side = fb.muscle_kind(tendon), tendon[len(fb.muscle_kind(tendon)) :]
    return np.array(
        [
            fb.PUBLISHED_MOMENT_ARMS[kind].get(fb.joint_kind(j), 0.0) if (j.endswith(side) or side == "") else 0.0
            for j in fb.JOINTS
        ]
    )


def test_moment_arms_at_standing_match_the_published_table(model):
    data = mujoco.MjData(model)
    R = _moment_arms_at(model, data, {})
    for i, t in enumerate(fb.TENDONS):
        pub = _published(t)
        np.testing.assert_array_equal(np.sign(np.round(R[i], 6)), np.sign(pub), err_msg=t)
        np.testing.assert_allclose(R[i], pub, atol=2e-4, err_msg=t)  # wrap radius = published arm
    r, left = R[:8], R[8:16]
    np.testing.assert_allclose(left[:, [3, 4, 5]], r[:, [0, 1, 2]], atol=1e-9)  # left = right


@pytest.mark.parametrize("joint", ["ankle_r", "knee_r", "hip_r", "lumbar", "cervical"])
def test_moment_arms_keep_their_sign_over_the_joint_range(model, joint):
    data = mujoco.MjData(model)
    lo, hi = model.jnt_range[model.joint(joint).id]
    col = fb.JOINTS.index(joint)
    arms = np.array([_moment_arms_at(model, data, {joint: q})[:, col] for q in np.linspace(lo, hi, 61)])
    for i, t in enumerate(fb.TENDONS):
        pub = _published(t)[col]
        if pub == 0:
            np.testing.assert_allclose(arms[:, i], 0.0, atol=1e-12, err_msg=t)
            continue
        ratio = arms[:, i] / pub
        assert ratio.min() > 0.15 and ratio.max() < 1.6, (t, joint, ratio.min(), ratio.max())


def test_moment_arm_is_the_length_derivative(model):
    """MuJoCo's ten_J against a central difference of ten_length at the squat posture."""
    data = mujoco.MjData(model)
    q = fb.squat_qpos(model)
    data.qpos[:] = q
    mujoco.mj_fwdPosition(model, data)
    R = fb.moment_arms(model, data)
    h = 1e-6
    for col, j in enumerate(fb.JOINTS):
        adr = model.joint(j).qposadr[0]
        lengths = []
        for s in (1, -1):
            data.qpos[:] = q
            data.qpos[adr] += s * h
            mujoco.mj_fwdPosition(model, data)
            lengths.append(data.ten_length.copy())
        np.testing.assert_allclose(R[:, col], -(lengths[0] - lengths[1]) / (2 * h), atol=1e-6)


def test_tendon_slack_lengths_follow_from_the_geometry(model):
    lengths = fb.reference_mtc_lengths(model)
    for kind, e in fb.MUSCLE_TABLE.items():
        assert fb.TENDON_SLACK_LENGTH[kind] == pytest.approx(lengths[kind] - e.l_opt / e.rho, abs=2e-4), kind
    # the paths are of the published muscle-tendon lengths' size (biarticular ones longer)
    for kind in fb.LEG_MUSCLES:
        e = fb.MUSCLE_TABLE[kind]
        assert 0.8 < lengths[kind] / (e.l_opt + e.l_slack) < 1.8, kind


def test_hill_params_are_valid_and_published():
    params = fb.hill_params()
    assert tuple(params) == fb.TENDONS
    assert params["SOL_l"] == params["SOL_r"]
    # Geyer & Herr 2010, Table I (F_max N, l_opt m, l_slack m) and Song & Geyer 2015 (RF)
    published = {
        "SOL": (4000, 0.04, 0.26),
        "TA": (800, 0.06, 0.24),
        "GAS": (1500, 0.05, 0.40),
        "VAS": (6000, 0.08, 0.23),
        "HAM": (3000, 0.10, 0.31),
        "GLU": (1500, 0.11, 0.13),
        "HFL": (2000, 0.11, 0.10),
        "RF": (1200, 0.08, 0.35),
    }
    for kind, (F, lo, ls) in published.items():
        e = fb.MUSCLE_TABLE[kind]
        assert (e.F_max, e.l_opt, e.l_slack) == (F, lo, ls)
    for t, p in params.items():
        e = fb.MUSCLE_TABLE[fb.muscle_kind(t)]
        assert p["l_opt"] == pytest.approx(e.l_opt / e.rho)
        hp = mus01(**p, dF_SEE0=0.4 * p["F_max"])  # validates
        assert 0.1 < hp.l_opt / hp.l_SEE0 < 1.6  # the stiffness range the Hill substeps were chosen for


def test_squat_targets_closed_form():
    t = fb.squat_targets(math.radians(-20.0))
    arcsin = math.degrees(math.asin(0.43 / 0.3957 * math.sin(math.radians(20.0))))
    assert arcsin == pytest.approx(21.82, abs=0.005)  # REFERENCE.md section 4
    assert math.degrees(t.ankle) == pytest.approx(-20.0)
    assert math.degrees(t.knee) == pytest.approx(arcsin + 20.0, abs=1e-9)
    assert math.degrees(t.hip) == pytest.approx(-arcsin, abs=1e-9)
    assert fb.squat_targets() == t
    assert fb.squat_targets(theta_an0=0.1).knee == pytest.approx(t.knee - 0.1)
    m = t.model_angles()
    assert m["ankle"] == pytest.approx(math.radians(20)) and m["knee"] < 0 < m["hip"]
    with pytest.raises(ValueError, match="theta_an"):
        fb.squat_targets(math.radians(-80.0))
    with pytest.raises(ValueError, match="positive"):
        fb.squat_targets(shank=0.0)


def test_squat_posture_keeps_the_hip_over_the_ankle_and_the_trunk_upright(model):
    data = mujoco.MjData(model)
    data.qpos[:] = fb.squat_qpos(model)
    mujoco.mj_kinematics(model, data)
    for side in SIDES:
        hip, ankle = data.xanchor[model.joint("hip" + side).id], data.xanchor[model.joint("ankle" + side).id]
        assert abs(hip[0] - ankle[0]) < 0.005  # 3.6 mm: OpenSim's knee sits that far behind the femur axis
        np.testing.assert_allclose(
            data.xmat[model.body("calcn" + side).id], data.xmat[model.body("pelvis").id], atol=1e-12
        )  # ankle + knee + hip = 0: foot and pelvis parallel
    for kind, value in fb.squat_targets().model_angles().items():
        lo, hi = model.jnt_range[model.joint(kind + "_r").id]
        assert lo + 0.05 < value < hi - 0.05  # the squat lies inside the joint ranges


def test_cost_scales_of_table_5():
    assert fb.S_THETA == {"hip": 1.92, "knee": 2.11, "ankle": 1.05, "lumbar": 0.52, "cervical": 1.05}
    assert fb.S_DTHETA == {"hip": 14.1, "knee": 28.4, "ankle": 12.6, "lumbar": 5.2, "cervical": 10.4}
    assert (fb.W_THETA, fb.W_DTHETA, fb.SQUAT_DURATION) == (2.0, 1.0, 0.9)
    assert {fb.joint_kind(j) for j in fb.JOINTS} == set(fb.S_THETA)


def test_joint_ranges_have_the_widths_of_the_angle_scales(model):
    for j in fb.JOINTS:
        lo, hi = model.jnt_range[model.joint(j).id]
        assert hi - lo == pytest.approx(fb.S_THETA[fb.joint_kind(j)], abs=0.011), j
        assert lo <= 0.0 <= hi


def test_only_the_body_and_the_floor_collide(model):
    floor = model.geom("floor").id
    for g in range(model.ngeom):
        if g == floor:
            continue
        hits_body = any(
            (model.geom_contype[g] & model.geom_conaffinity[h]) or (model.geom_contype[h] & model.geom_conaffinity[g])
            for h in range(model.ngeom)
            if h not in (g, floor)
        )
        assert not hits_body, model.geom(g).name


class _Stand:
    """A do-nothing task that starts from the standing keyframe (a Task subclass, built lazily)."""

    @staticmethod
    def make():
        from myomorph.tasks.base import StepResult, Task

        class Stand(Task):
            name = "stand"
            max_episode_steps = 100

            def bind(self, model, body):
                pass

            def reset(self, model, data, rng):
                fb.stand_pose(model, data)

            def obs_terms(self):
                return []

            def observe(self, model, data):
                return []

            def evaluate(self, model, data, control):
                return StepResult(0.0, {})

        return Stand()


@pytest.fixture(scope="module")
def hill_env():
    from myomorph.envs.base import MorphologyEnv
    from myomorph.morphologies.hill import HillMuscle

    env = MorphologyEnv(full_body(), HillMuscle(params=fb.hill_params()), _Stand.make())
    yield env
    env.close()


def test_hill_muscles_on_the_full_body_relaxed_torques_are_small(hill_env):
    """The existing HillMuscle runs on this body unchanged; at rest its passive torques are small."""
    env = hill_env
    assert env.morphology.muscle_names == fb.TENDONS and env.action_space.shape == (20,)
    _, info = env.reset(seed=0)
    act = info["actuator"]
    tau = act["joint_torque"]
    assert np.all(np.isfinite(tau)) and np.abs(tau).max() < 10.0  # N m; measured max 5.3 (hip, HFL's PEE)
    assert np.all(act["force"] >= 0) and act["force"].max() < 100.0  # N, of F_max 800..6000
    table = {row["muscle"]: row for row in env.morphology.parameter_table()}
    for t in fb.TENDONS:  # fibre length at standing (inextensible tendon), in l_opt
        assert 0.45 < table[t]["rest_fibre"] < 1.1, (t, table[t]["rest_fibre"])
    for _ in range(5):
        _, _, terminated, _, info = env.step(np.full(20, 0.01))
        assert not terminated and np.all(np.isfinite(info["actuator"]["force"]))


def test_hill_batch_equals_the_env_loop_on_the_full_body(hill_env):
    from myomorph.envs.hill_batch import HillBatch

    env = hill_env
    controls = np.random.default_rng(3).uniform(0.0, 0.5, size=(2, 8, 20))
    traj = HillBatch(env, seed=0).simulate(controls)
    env.reset(seed=0)
    qpos = [env.data.qpos.copy()]
    for k in range(controls.shape[1]):
        env.step(controls[1, k])
        qpos.append(env.data.qpos.copy())
    np.testing.assert_array_equal(traj.qpos[1], np.array(qpos))
    assert not traj.diverged.any()


def test_joint_limits_are_one_sided(model):
    """Inside its range a controlled joint feels no limit force; beyond it, a restoring one."""
    data = mujoco.MjData(model)
    knee = model.joint("knee_r").id

    def limit_force(q):
        fb.stand_pose(model, data)
        data.qpos[model.jnt_qposadr[knee]] = q
        data.qpos[2] += 0.5  # off the floor: no contacts
        mujoco.mj_forward(model, data)
        rows = [
            i
            for i in range(data.nefc)
            if data.efc_type[i] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT and data.efc_id[i] == knee
        ]
        return data.qfrc_constraint[model.jnt_dofadr[knee]], rows

    for q in (-2.0, -1.0, -0.01):
        tau, rows = limit_force(q)
        assert rows == [] and tau == 0.0
    tau, rows = limit_force(0.05)  # 0.05 rad past the extension limit
    assert len(rows) == 1 and tau < -1.0  # pushes the knee back into flexion
    tau2, _ = limit_force(-2.11 - 0.05)  # past the flexion limit
    assert tau2 > 1.0


def test_halving_the_physics_step_with_hill_muscles():
    """ArmHill's criterion on this body: a 0.9 s triphasic stimulation (c = 0.3 s, legs
    symmetric) from standing moves the joint angles by < 1e-3 rad when the 1 ms step is halved.
    Measured 9.9e-5 rad (with MuJoCo's default contact solimp 0.9 0.95 0.001: 2.4e-3)."""
    from myomorph.envs.base import MorphologyEnv
    from myomorph.morphologies.hill import HillMuscle

    phases = np.random.default_rng(1).uniform(0.0, 0.4, size=(3, 20))
    phases[:, 8:16] = phases[:, :8]
    stim = np.repeat(phases, 30, axis=0)
    runs = []
    for dt, skip in ((0.001, 10), (0.0005, 20)):
        env = MorphologyEnv(
            full_body(), HillMuscle(params=fb.hill_params()), _Stand.make(), timestep=dt, frame_skip=skip
        )
        env.reset(seed=0)
        q = []
        for u in stim:
            _, _, terminated, _, _ = env.step(u)
            assert not terminated
            q.append(env.data.qpos[7:15].copy())
        runs.append(np.array(q))
    assert np.ptp(runs[0], axis=0).max() > 0.3  # it does move
    assert np.abs(runs[0] - runs[1]).max() < 1e-3
