"""The planar Biped model: OpenSim gait10dof18musc segment data, standing pose, knee coupling,
physics settings, passive behaviour."""

import mujoco
import numpy as np
import pytest

from myomorph.models import biped
from myomorph.models.biped import (
    FRAME_SKIP,
    JOINTS,
    RANGES,
    ROOT_JOINTS,
    SEGMENT_MASSES,
    STANDING_COM_HEIGHT,
    STANDING_HEAD_TOP,
    STANDING_PELVIS_HEIGHT,
    TOTAL_MASS,
    knee_translation,
)
from myomorph.tasks.hopping import satisfy_joint_equalities

# REFERENCE.md §4, written out again here (an independent copy of the published fit)
T1 = (-0.00363925, -0.00626677, 0.00280689, 0.00134038, -0.000677624)
T2 = (-0.395713, 0.00341345, -0.00558653, 0.000669664, 0.000567409)
# OpenSim gait10dof18musc knee_r SimmSpline knots within the knee range (x: knee angle)
SPLINE_T1 = {
    -2.0944: -0.0032,
    -1.74533: 0.00179,
    -1.39626: 0.00411,
    -1.0472: 0.0041,
    -0.698132: 0.00212,
    -0.349066: -0.001,
    -0.174533: -0.0031,
}
SPLINE_T2 = {
    -2.0944: -0.4226,
    -1.22173: -0.4082,
    -0.523599: -0.399,
    -0.349066: -0.3976,
    -0.174533: -0.3966,
    0.159149: -0.395264,
}


def poly(c, q):
    return sum(a * q**k for k, a in enumerate(c))


@pytest.fixture(scope="module")
def model():
    return biped().spec().compile()


def _forward(model, qpos=None):
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return data


def test_body_model_names_the_seven_hinges_in_reference_order():
    body = biped()
    assert body.joints == ("lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")
    assert body.frame_skip == FRAME_SKIP == 5
    for key in ("skull", "pelvis", "torso", "tibia_r", "tibia_l"):
        assert key in body.sites


def test_total_mass_is_opensims(model):
    assert model.body_mass.sum() == pytest.approx(75.1646, abs=1e-9)
    legs = 2 * sum(SEGMENT_MASSES[k] for k in ("femur", "tibia", "talus", "calcn", "toes"))
    assert SEGMENT_MASSES["pelvis"] + SEGMENT_MASSES["torso"] + legs == pytest.approx(TOTAL_MASS, abs=1e-9)
    assert model.body("torso").mass[0] == pytest.approx(34.2366)
    assert model.body("femur_r").mass[0] == model.body("femur_l").mass[0] == pytest.approx(9.3014)


def test_segment_inertias_and_com_offsets_follow_opensim(model):
    # OpenSim (x fwd, y up, z right) -> MuJoCo (x fwd, z up, -y right): I (xx, yy, zz) -> (xx, zz, yy)
    torso = model.body("torso")
    assert torso.inertia == pytest.approx([1.4745, 1.4314, 0.7555])
    assert torso.ipos == pytest.approx([-0.03, 0.0, 0.32])
    femur = model.body("femur_r")
    assert femur.inertia == pytest.approx([0.1339, 0.1412, 0.0351])
    assert femur.ipos == pytest.approx([0.0, 0.0, -0.17])
    assert model.body("tibia_l").ipos == pytest.approx([0.0, 0.0, -0.1867])
    assert model.body("calcn_r").ipos == pytest.approx([0.1, 0.0, 0.03])
    assert model.body("pelvis").ipos == pytest.approx([-0.0707, 0.0, 0.0])


def test_standing_heights_at_qpos0(model):
    data = _forward(model)
    assert data.xpos[model.body("pelvis").id, 2] == pytest.approx(STANDING_PELVIS_HEIGHT, abs=1e-9)
    assert STANDING_PELVIS_HEIGHT == pytest.approx(0.946, abs=0.005)  # REFERENCE §4
    com = data.subtree_com[model.body("pelvis").id]
    assert com[2] == pytest.approx(0.969, abs=0.002)  # REFERENCE §4
    assert com[2] == pytest.approx(STANDING_COM_HEIGHT, abs=1e-4)
    # COM from the segment table by hand: masses times standing heights of their centres
    knee = STANDING_PELVIS_HEIGHT - 0.0661 + T2[0]
    ankle = knee - 0.43
    calcn = ankle - 0.04195
    heights = {
        "pelvis": STANDING_PELVIS_HEIGHT,
        "femur": STANDING_PELVIS_HEIGHT - 0.0661 - 0.17,
        "tibia": knee - 0.1867,
        "talus": ankle,
        "calcn": calcn + 0.03,
        "toes": calcn - 0.002 + 0.006,
        "torso": STANDING_PELVIS_HEIGHT + 0.0815 + 0.32,
    }
    by_hand = sum(SEGMENT_MASSES[k] * h * (1 if k in ("pelvis", "torso") else 2) for k, h in heights.items())
    assert com[2] == pytest.approx(by_hand / TOTAL_MASS, abs=1e-9)
    head_top = data.site_xpos[model.site("skull").id, 2] + model.geom("head").size[0]
    assert head_top == pytest.approx(STANDING_HEAD_TOP, abs=1e-6)


def test_feet_flat_on_the_floor_at_qpos0(model):
    data = _forward(model)
    floor = model.geom("floor").id
    touching = {model.geom(c.geom2 if c.geom1 == floor else c.geom1).name for c in data.contact}
    assert touching == {"foot_r", "toes_r", "foot_l", "toes_l"}
    assert all(abs(c.dist) < 1e-9 for c in data.contact)
    for name in ("heel_r", "heel_l"):
        assert data.site_xpos[model.site(name).id, 2] == pytest.approx(0.0, abs=1e-9)


def test_joint_ranges_and_physics_settings(model):
    for name, (lo, hi) in RANGES.items():
        j = model.joint(name)
        assert j.range == pytest.approx([lo, hi])
        assert model.jnt_limited[j.id]
        assert model.dof_damping[j.dofadr[0]] == 1.0 and model.dof_armature[j.dofadr[0]] == 1.0
    for name in ROOT_JOINTS:
        j = model.joint(name)
        assert not model.jnt_limited[j.id]
        assert model.dof_damping[j.dofadr[0]] == 0.0 and model.dof_armature[j.dofadr[0]] == 0.0
    assert model.joint("pelvis_ty").axis == pytest.approx([0, 0, 1])
    assert model.joint("pelvis_tx").axis == pytest.approx([1, 0, 0])
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert model.opt.iterations == 50 and model.opt.tolerance == 1e-10
    assert model.opt.gravity == pytest.approx([0, 0, -9.81])
    for name in ("foot_r", "toes_l", "floor", "shank_r"):
        g = model.geom(name)
        assert g.friction[0] == 0.9 and g.condim[0] == 3 and g.margin[0] == 0.001
        assert g.solref == pytest.approx([0.02, 1]) and g.solimp[:3] == pytest.approx([0.8, 0.8, 0.01])
    cam = model.camera("track")
    assert cam.mode[0] == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    assert model.cam_bodyid[cam.id] == model.body("pelvis").id


def test_self_collisions_only_between_torso_and_thighs(model):
    def collide(a, b):
        ga, gb = model.geom(a), model.geom(b)
        return bool((ga.contype & gb.conaffinity) | (gb.contype & ga.conaffinity))

    assert collide("trunk", "thigh_r") and collide("head", "thigh_l")
    assert not collide("thigh_r", "thigh_l") and not collide("shank_r", "shank_l")
    assert not collide("foot_r", "foot_l") and not collide("trunk", "shank_r")
    for name in ("pelvis", "trunk", "head", "thigh_r", "shank_l", "foot_r", "toes_l"):
        assert collide(name, "floor")


def test_polynomial_fits_opensims_knee_splines():
    for q, y in SPLINE_T1.items():
        assert poly(T1, q) == pytest.approx(y, abs=1.5e-3)
    for q, y in SPLINE_T2.items():
        assert poly(T2, q) == pytest.approx(y, abs=1.5e-3)
    q = np.linspace(-2.0944, 0.174533, 7)
    t1, t2 = knee_translation(q)
    assert t1 == pytest.approx(poly(T1, q), abs=1e-15) and t2 == pytest.approx(poly(T2, q), abs=1e-15)


@pytest.mark.parametrize("side", ["r", "l"])
def test_knee_coupling_follows_the_polynomial_over_the_range(model, side):
    data = mujoco.MjData(model)
    femur, tibia = model.body(f"femur_{side}").id, model.body(f"tibia_{side}").id
    eq_rows = mujoco.mjtConstraint.mjCNSTR_EQUALITY
    for q in np.linspace(*RANGES[f"knee_{side}"], 13):
        data.qpos[:] = model.qpos0
        data.qpos[model.joint(f"knee_{side}").qposadr[0]] = q
        satisfy_joint_equalities(model, data)
        mujoco.mj_forward(model, data)
        assert np.abs(data.efc_pos[data.efc_type == eq_rows]).max() < 1e-12  # MuJoCo's own residual
        # tibia origin in the femur frame = (t1(q), t2(q)) of REFERENCE §4
        rel = data.xmat[femur].reshape(3, 3).T @ (data.xpos[tibia] - data.xpos[femur])
        assert rel[0] == pytest.approx(poly(T1, q), abs=1e-12)
        assert rel[2] == pytest.approx(poly(T2, q), abs=1e-12)


def test_knee_constraint_holds_under_the_body_weight(model):
    """Soft equality constraints: while the passive body collapses onto the floor, the knee slides
    stay within 2 mm of the polynomial."""
    data = mujoco.MjData(model)
    worst = 0.0
    for _ in range(1000):
        mujoco.mj_step(model, data)
        worst = max(worst, np.abs(data.efc_pos[data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]).max())
    assert worst < 2e-3


def _divergence_warnings(data):
    return sum(
        int(data.warning[w].number)
        for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS)
    )


def test_passive_biped_settles_for_2s_without_divergence(model):
    """Zero control (no actuators): it folds onto the floor, finite, nothing through the floor,
    the pelvis between 5 cm and 1.5 cm above its standing height."""
    data = mujoco.MjData(model)
    pelvis = model.body("pelvis").id
    body_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    heights = []
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        heights.append(data.xpos[pelvis, 2])
        lowest = min(data.geom_xpos[g, 2] - model.geom_rbound[g] for g in body_geoms)
        assert lowest > -0.3  # bounding spheres; the exact check follows at the end
    assert _divergence_warnings(data) == 0
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
    assert 0.05 < min(heights) and max(heights) < STANDING_PELVIS_HEIGHT + 0.015
    assert heights[-1] < 0.5  # it fell (no muscles, no motors)
    contacts = [c.dist for c in data.contact]
    assert contacts and min(contacts) > -0.01  # at most 1 cm of soft-contact penetration


def test_passive_legs_under_a_held_pelvis_come_to_rest_within_their_ranges():
    """Pelvis fixed at standing height (root joints removed), feet on the floor, zero control:
    after 2 s the joints rest inside their ranges (the torso has fallen back onto its lumbar limit)."""
    spec = biped().spec()
    for name in ROOT_JOINTS:
        spec.delete(spec.joint(name))
    held = spec.compile()
    data = mujoco.MjData(held)
    for _ in range(1000):
        mujoco.mj_step(held, data)
    assert _divergence_warnings(data) == 0
    assert np.abs(data.qvel).max() < 0.2
    for name, (lo, hi) in RANGES.items():
        q = data.qpos[held.joint(name).qposadr[0]]
        assert lo - 0.02 <= q <= hi + 0.02, name
    for name in ("knee_r", "knee_l", "hip_r", "ankle_l"):
        assert abs(data.qpos[held.joint(name).qposadr[0]]) < 0.2  # legs still stand
    assert data.qpos[held.joint("lumbar").qposadr[0]] == pytest.approx(RANGES["lumbar"][1], abs=0.02)


def test_joints_listed_in_model_exist_and_are_hinges(model):
    for name in JOINTS:
        assert model.joint(name).type[0] == mujoco.mjtJoint.mjJNT_HINGE
