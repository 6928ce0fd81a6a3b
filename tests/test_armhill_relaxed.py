"""ArmHill's relaxed arm hangs: the relaxed-posture rule of the Hill muscles (docs/models.md)."""

import mujoco
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.envs.domains.arm_hill import REST_SLACK, TAU_MAX
from myomorph.models.arm_hill import hand_ball_contacts
from myomorph.muscles import equilibrium_state, mus01
from myomorph.muscles import hill as hill_np


def _muscle_env(task="ArmHillBallHit", **morphology_kwargs):
    env = make_env(task, "muscle", morphology_kwargs=morphology_kwargs or None)
    env.reset(seed=0)
    env.data.qvel[:] = 0.0
    return env


def _passive_joint_torque(env):
    """Joint torque J^T F of the muscles at the reset state (u = 0, static equilibrium), by hand."""
    morph = env.morphology
    mujoco.mj_forward(env.model, env.data)
    l_mtc = env.data.ten_length[morph._tid]
    gamma, l_ce = equilibrium_state(l_mtc, np.full(6, 0.01), morph.params, morph.act_params)
    a = hill_np.activation(gamma, l_ce, morph.params, morph.act_params)
    force = hill_np.F_SEE(l_mtc, l_ce, morph.params)  # = a F_isom F_max + F_PEE at rest
    J = np.zeros((env.model.ntendon, env.model.nv))
    mujoco.mju_sparse2dense(J, env.data.ten_J, env.model.ten_J_rownnz, env.model.ten_J_rowadr, env.model.ten_J_colind)
    return -J[morph._tid][:, :2].T @ force, hill_np.F_PEE(l_ce, morph.params), a


def test_passive_torque_at_the_hanging_posture_is_small():
    env = _muscle_env()
    assert np.allclose(env.data.qpos[:2], 0.0)
    tau, f_pee, _ = _passive_joint_torque(env)
    assert np.all(f_pee == 0.0)  # every PEE slack at q = 0
    assert np.all(np.abs(tau) < 0.1 * np.asarray(TAU_MAX)), tau
    assert np.all(np.abs(tau) < 0.2)  # only the resting activation (a ~ 0.005) pulls: ~0.04 N m
    # the env applies the same torque (its muscle force is the step average: near the static one)
    info = env.step(np.zeros(6))[4]
    assert np.allclose(info["actuator"]["joint_torque"], tau, atol=0.02)
    # without the rule the stretched flexors pull tens of N m (the defect this rule fixes)
    old, _, _ = _passive_joint_torque(_muscle_env(rest_slack=None))
    assert old[0] > 30.0 and old[1] > 8.0


def test_relaxed_arm_stays_hanging_for_3_s():
    for task in ("ArmHillBallHit", "ArmHillSmoothReach"):
        env = _muscle_env(task)
        q = []
        for _ in range(300 if task == "ArmHillBallHit" else 90):
            env.step(np.zeros(6))
            q.append(env.data.qpos[:2].copy())
        assert np.degrees(np.abs(np.array(q)).max()) < 2.0
    # the old rule lifts the arm by tens of degrees in 3 s
    env = _muscle_env(rest_slack=None)
    for _ in range(300):
        env.step(np.zeros(6))
    assert np.degrees(env.data.qpos[0]) > 15.0


def test_shifted_pee_keeps_its_stiffness():
    env = _muscle_env()
    p = env.morphology.params
    base = mus01()
    rows = {r["muscle"]: r for r in env.morphology.parameter_table()}
    for i, name in enumerate(env.morphology.muscle_names):
        fibre = rows[name]["rest_fibre"]
        if fibre + REST_SLACK > base.L_PEE0:  # the flexors: PEE moved to rest fibre + slack
            assert p.L_PEE0[i] == pytest.approx(fibre + REST_SLACK, rel=1e-12)
        else:
            assert p.L_PEE0[i] == base.L_PEE0 and p.F_PEE[i] == base.F_PEE
        # the same curve, shifted: x l_opt beyond the onset gives the base set's force there
        for x in (0.02, 0.1, 0.3):
            shifted = hill_np.F_PEE((p.L_PEE0[i] + x) * p.l_opt[i], p[i])
            reference = p.F_max[i] * base.F_PEE * (x / (1.0 + base.dW_des - base.L_PEE0)) ** base.nu_PEE
            assert shifted == pytest.approx(reference, rel=1e-9)


def test_fibres_stay_physiological_over_the_reach():
    """Over the reach's posture box (0..90 deg both joints), relaxed or fully activated, the
    static fibre length stays in 0.5-1.5 l_opt."""
    env = _muscle_env()
    morph, d = env.morphology, mujoco.MjData(env.model)
    for gamma in (0.01, 1.0):
        for qs in np.linspace(0.0, np.pi / 2, 7):
            for qe in np.linspace(0.0, np.pi / 2, 7):
                d.qpos[:2] = qs, qe
                mujoco.mj_fwdPosition(env.model, d)
                l_ce = equilibrium_state(d.ten_length[morph._tid], np.full(6, gamma), morph.params, morph.act_params)[1]
                fibre = l_ce / morph.params.l_opt
                assert np.all((fibre > 0.5) & (fibre < 1.5)), (qs, qe, gamma, fibre)


def test_zero_control_muscle_arm_misses_the_ball():
    env = make_env("ArmHillBallHit", "muscle")
    env.reset(seed=0)
    total, contacts = 0.0, 0
    for _ in range(env.task.max_episode_steps):
        _, r, term, trunc, info = env.step(np.zeros(6))
        total += r
        contacts += hand_ball_contacts(env.model, env.data)
    assert total == 0.0 and contacts == 0


def test_smooth_reach_starts_from_the_hanging_arm():
    for morph in ("muscle", "torque"):
        env = make_env("ArmHillSmoothReach", morph)
        env.reset(seed=0)
        assert np.allclose(env.data.qpos[:2], 0.0)


def test_bad_rest_slack_is_named():
    with pytest.raises(ValueError, match="rest_slack"):
        make_env("ArmHillBallHit", "muscle", morphology_kwargs={"rest_slack": -0.1})
    with pytest.raises(ValueError, match="rest_slack"):  # pushes SF's onset past 1 + dW_des
        make_env("ArmHillBallHit", "muscle", morphology_kwargs={"rest_slack": 0.2}).reset(seed=0)
