"""FullBody squat and jump tasks, their envs, the hip force, and the Hill muscle on this body."""

import importlib
import math

import mujoco
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop, make_simulator
from myomorph.perturbations import HipForce
from myomorph.tasks.jump import jump_cost, liftoff_index
from myomorph.tasks.squat import squat_cost, squat_target_angles

fb = importlib.import_module("myomorph.models.full_body")


# --- closed-form costs -----------------------------------------------------------------------------
def test_squat_cost_closed_form():
    theta_des = squat_target_angles()
    s_t, s_d = np.array([1.05, 2.11, 1.92] * 2 + [0.52, 1.05]), np.array([12.6, 28.4, 14.1] * 2 + [5.2, 10.4])
    T = 4
    q = np.tile(theta_des, (1, T, 1))
    q[0, :, 1] += 0.1  # right knee 0.1 rad off at every step
    dq = np.zeros((1, T, 8))
    dq[0, 2, 7] = 2.0  # the neck moves once at 2 rad/s
    cost, terms = squat_cost(q, dq, theta_des, s_t, s_d)
    assert terms["angle"][0] == pytest.approx(T * 2.0 / 2.11 * 0.01)
    assert terms["velocity"][0] == pytest.approx(1.0 / 10.4 * 4.0)
    assert cost[0] == pytest.approx(terms["angle"][0] + terms["velocity"][0])
    q[0, 1, 0] = np.nan
    cost, terms = squat_cost(q, dq, theta_des, s_t, s_d)
    assert cost[0] == 1e6 and terms["angle"][0] == 0.0


def test_squat_targets_in_model_signs():
    t = squat_target_angles()
    arcsin = math.degrees(math.asin(0.43 / 0.3957 * math.sin(math.radians(20.0))))  # 21.82 deg
    np.testing.assert_allclose(np.degrees(t[:3]), [20.0, -(20.0 + arcsin), arcsin], atol=1e-9)
    np.testing.assert_array_equal(t[3:6], t[:3])
    assert t[6] == t[7] == 0.0


def test_jump_cost_closed_form_at_liftoff():
    T = 5
    p = np.zeros((2, T, 3))
    v = np.zeros((2, T, 3))
    touch = -np.ones((2, T, 10)) * 1e-3  # clearance: every sphere 1 mm into the floor
    p[:, :, 2] = np.linspace(0.7, 1.1, T)
    v[:, :, 2] = np.arange(T, dtype=float)  # 0..4 m/s
    p[:, :, 0] = 0.03
    p[:, :, 1] = -0.02
    touch[0, 3:] = 0.01  # trajectory 0 lifts off at sample 3; trajectory 1 never does
    touch[1, 2, :9] = 0.01  # one sphere still touching: not airborne
    assert list(liftoff_index(touch)) == [3, T - 1]
    cost, terms = jump_cost(p, v, touch, gravity=9.81, com0=np.array([[0.01, 0.0, 0.0]] * 2))
    z0, z1 = p[0, 3, 2], p[1, T - 1, 2]
    assert terms["height"][0] == pytest.approx(-(z0 + 3.0**2 / (2 * 9.81)))
    assert terms["height"][1] == pytest.approx(-(z1 + 4.0**2 / (2 * 9.81)))
    np.testing.assert_allclose(terms["drift"], 0.02 + 0.02)
    np.testing.assert_allclose(cost, terms["height"] + terms["drift"])
    v[1, -1, 2] = -3.0  # falling at the fallback sample: no credit for the speed
    assert jump_cost(p, v, touch)[1]["height"][1] == pytest.approx(-z1)


# --- the envs -----------------------------------------------------------------------------------------
def _contact_normal_force(model, data):
    total = 0.0
    f = np.zeros(6)
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, f)
        total += f[0]
    return total


@pytest.mark.parametrize("task", ["FullBodySquat", "FullBodyJump"])
def test_the_start_is_a_standing_equilibrium(task):
    """At the task's start, with the controlled joints held there (the muscles' job), the floor
    carries the body's weight through all 10 contact spheres and the body stays at rest."""
    env = make_env(task, "torque", task_kwargs={"qvel_noise": 0.0})
    env.reset(seed=0)
    start = env.data.qpos.copy()
    np.testing.assert_array_equal(env.data.qvel, 0.0)
    if task == "FullBodyJump":
        q = start[[env.model.joint(j).qposadr[0] for j in fb.JOINTS]]
        np.testing.assert_allclose(q, squat_target_angles(), atol=1e-12)
    spec = fb.full_body().spec()
    for j in fb.JOINTS:  # hold each controlled hinge at its start angle
        eq = spec.add_equality()
        eq.type, eq.objtype, eq.name1 = mujoco.mjtEq.mjEQ_JOINT, mujoco.mjtObj.mjOBJ_JOINT, j
        eq.data[:5] = 0.0
        eq.data[0] = start[env.model.joint(j).qposadr[0]]
        eq.solref = [0.002, 1.0]
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = start
    mujoco.mj_forward(model, data)
    weight = model.body_subtreemass[0] * 9.81
    assert data.ncon == 10
    forces = []
    for _ in range(500):  # 0.5 s
        mujoco.mj_step(model, data)
        forces.append(_contact_normal_force(model, data))
    assert np.abs(data.qpos[:3] - start[:3]).max() < 5e-3  # the pelvis moves < 5 mm
    assert np.abs(data.qvel[:6]).max() < 0.02 and data.ncon >= 8
    assert np.mean(forces[-100:]) == pytest.approx(weight, rel=0.01)  # at rest on the floor


def test_per_step_rewards_sum_to_the_batched_cost_muscle_jump():
    args = {"task": "FullBodyJump", "morphology": "muscle", "task_kwargs": {"qvel_noise": 0.0}}
    env = make_env(**args)
    env.reset(seed=0)
    controls = np.random.default_rng(2).uniform(0, 1, (1, 25, env.action_space.shape[0]))
    rewards = [env.step(u)[1] for u in controls[0]]
    traj = make_simulator(args, seed=0, workers=1).simulate(controls)
    cost, _ = env.task.episode_cost(traj, env.model)
    assert sum(rewards) == pytest.approx(-cost[0], rel=1e-9, abs=1e-9)


def test_a_strong_push_lifts_off_and_is_detected():
    """Full extension torques from the squat: the body leaves the floor; the cost freezes there."""
    env = make_env("FullBodyJump", "torque", task_kwargs={"qvel_noise": 0.0})
    env.reset(seed=0)
    z0 = float(env.data.subtree_com[0][2])
    u = np.array([-1.0, 1.0, -1.0, 0.0, 0.0])  # plantarflex, extend knee and hip
    infos = [env.step(u)[4] for _ in range(40)]
    lifted = [i["lifted_off"] for i in infos]
    assert any(lifted)
    k = lifted.index(True)
    after = [sum(i["cost_terms"].values()) for i in infos[k + 1 :]]
    np.testing.assert_array_equal(after, 0.0)
    assert infos[-1]["jump_height"] > z0 + 0.1  # rose well above the squat's COM
    assert infos[-1]["jump_height"] == pytest.approx(-sum(i["cost_terms"]["height"] for i in infos))


def test_symmetric_commands():
    env = make_env("FullBodySquat", "muscle")
    assert env.action_space.shape == (12,)
    full = env.morphology.expand(np.arange(12.0))
    names = env.morphology.command_names()
    for left, right in fb.MIRROR.items():
        if left in names:
            assert full[names.index(left)] == full[names.index(right)]
    torque = make_env("FullBodySquat", "torque")
    assert torque.action_space.shape == (5,)
    const_r = make_env("FullBodySquat", "muscle-const-r")
    assert const_r.action_space.shape == (12,)


# --- the hip force --------------------------------------------------------------------------------------
def test_hip_force_acts_exactly_in_its_window_and_changes_momentum_by_its_impulse():
    force = (300.0, 0.0, -200.0)
    env = make_env("FullBodySquat", "torque", task_kwargs={"qvel_noise": 0.0}, perturbations=[HipForce(force)])
    env.model.opt.gravity[:] = 0.0
    env.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    env.reset(seed=0)
    mass = env.model.body_subtreemass[env.model.body("pelvis").id]
    active, momentum = [], [mass * env.data.sensordata[3:6]]
    for _ in range(60):
        env.step(np.zeros(5))
        active.append(env.timed_forces[0].active)
        momentum.append(mass * env.data.sensordata[3:6])
        np.testing.assert_array_equal(env.data.xfrc_applied, 0.0)  # removed after each step
    assert [k for k, a in enumerate(active) if a] == [45, 46, 47, 48, 49]  # t = 0.45 .. 0.49 s
    np.testing.assert_allclose(momentum[50] - momentum[45], np.array(force) * 0.05, atol=1e-6)
    np.testing.assert_allclose(momentum[45] - momentum[0], 0.0, atol=1e-9)


def test_hip_force_validation_and_batches():
    with pytest.raises(ValueError, match="force"):
        HipForce((1.0, 2.0))
    with pytest.raises(ValueError, match="start"):
        HipForce(start=0.5, stop=0.4)
    with pytest.raises(ValueError, match="no body"):
        make_env("FullBodySquat", "torque", perturbations=[HipForce(body="wing")])
    args = {"task": "FullBodySquat", "morphology": "torque", "perturbations": [HipForce()]}
    assert isinstance(make_simulator(args, workers=1), EnvLoop)  # the native batch would miss it


def test_mpc_config_passes_the_hip_force_to_the_plant_only():
    from myomorph.optim.config import MPCConfig

    cfg = MPCConfig.from_dict({"task": "FullBodySquat", "hip_force": [400, 0, 0]})
    assert cfg.plant_perturbations() == [HipForce((400.0, 0.0, 0.0), "pelvis", 0.45, 0.5)]
    assert "perturbations" not in cfg.env_args()
    assert MPCConfig.from_dict({"task": "FullBodySquat"}).plant_perturbations() == []


# --- the Hill muscle on this body -----------------------------------------------------------------------
def _squat_stimulation(steps=90):
    """A squat-like pattern (12 symmetric commands): knee and hip flexors, then extensors hold."""
    u = np.full((steps, 12), 0.05)
    t = np.arange(steps) * 0.01
    lm = list(fb.LEG_MUSCLES)
    down, hold = t < 0.3, t >= 0.3
    u[np.ix_(down, [lm.index("HAM"), lm.index("TA"), lm.index("HFL")])] = 0.3
    u[np.ix_(hold, [lm.index("VAS"), lm.index("SOL"), lm.index("GLU")])] = 0.25
    u[:, 8:] = 0.1  # trunk and neck co-contract
    return u


def test_hill_force_balance_at_every_step_of_a_squat():
    from myomorph.envs.base import MorphologyEnv
    from hill_recording import RecordingHillMuscle

    from myomorph.muscles import hill as ref
    from myomorph.tasks.squat import FullBodySquat

    morph = RecordingHillMuscle(params=fb.hill_params())
    morph.symmetric = True
    env = MorphologyEnv(fb.full_body(), morph, FullBodySquat(qvel_noise=0.0))
    env.reset(seed=0)
    for u in _squat_stimulation():
        assert not env.step(u)[4]["diverged"]
    assert len(morph.log) > 900
    scale = morph.params.F_max.max()
    for l_mtc, dl_mtc, gamma, l_ce, force in morph.log:
        a = ref.activation(gamma, l_ce, morph.params, morph.act_params)
        r = ref.contraction(l_mtc, dl_mtc, a, l_ce, morph.params)
        assert not r.guarded.any()
        np.testing.assert_allclose(r.F_SEE + r.F_SDE, r.F_CE + r.F_PEE, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(force, r.F_MTU, rtol=1e-10, atol=1e-9)


def test_halving_the_physics_step_on_a_squat():
    """ArmHill's criterion on the squat env (symmetric commands, 0.9 s): < 1e-3 rad."""
    u = _squat_stimulation()
    runs = []
    for dt, skip in ((0.001, 10), (0.0005, 20)):
        env = make_env("FullBodySquat", "muscle", task_kwargs={"qvel_noise": 0.0}, timestep=dt, frame_skip=skip)
        env.reset(seed=0)
        q = []
        for step in u:
            assert not env.step(step)[4]["diverged"]
            q.append(env.data.qpos[7:15].copy())
        runs.append(np.array(q))
    assert np.ptp(runs[0], axis=0).max() > 0.2  # it does move
    assert np.abs(runs[0] - runs[1]).max() < 1e-3


@pytest.mark.parametrize("morphology", ["muscle", "torque"])
def test_batch_equals_the_env_loop_on_the_jump(morphology):
    args = {"task": "FullBodyJump", "morphology": morphology}
    env = make_env(**args)
    lo, hi = env.action_space.low, env.action_space.high
    controls = np.random.default_rng(5).uniform(lo, hi, (2, 12, lo.size)) * (0.3 if morphology == "torque" else 1.0)
    batch = make_simulator(args, seed=3, workers=1).simulate(controls)
    loop = EnvLoop(make_env(**args), seed=3).simulate(controls)
    for key in ("qpos", "qvel", "sensordata"):
        np.testing.assert_array_equal(getattr(batch, key), getattr(loop, key))
    assert not batch.diverged.any()
    assert math.isfinite(float(env.task.episode_cost(batch, env.model)[0][0]))


def test_shipped_full_body_specs_expand():
    from myomorph.experiments.spec import load_spec
    from myomorph.optim.config import MPCConfig

    fig9 = load_spec("fig9_squat_mpc_force")
    runs = fig9.expand()
    assert len(runs) == 2 * 7 * 5
    forces = {tuple(r.config["hip_force"]) for r in runs}
    assert (0.0, 0.0, 0.0) in forces and (600.0, 0.0, 0.0) in forces and (0.0, 0.0, -600.0) in forces
    pushed = MPCConfig.from_dict(next(r.config for r in runs if r.config["hip_force"] == [600.0, 0.0, 0.0]))
    assert pushed.plant_perturbations() == [HipForce((600.0, 0.0, 0.0))]
    assert len(fig9.expand(quick=True)) == 4
    assert len(load_spec("fig3_oc_fullbody").expand()) == 2 * 2 * 3 * 5
    ablations = load_spec("fig11_ablations_fullbody").expand()
    assert {r.config["morphology"] for r in ablations} == {
        "muscle",
        "torque",
        "muscle-no-fl",
        "muscle-const-r",
        "muscle-no-fv",
        "muscle-no-actdyn",
    }
    # the optional MPC fields stay out of other specs' resolved configs (their run ids are unchanged)
    assert all("hip_force" not in r.config for r in load_spec("fig7_mpc").expand())


def test_squat_force_figure_from_saved_files(tmp_path):
    import json

    from myomorph.report.squat_force import plot_sweep

    for morph, force in (("muscle", [0.0, 0.0, 0.0]), ("torque", [600.0, 0.0, 0.0]), ("muscle", [600.0, 0.0, 0.0])):
        run = tmp_path / f"{morph}_{force[0]:g}"
        run.mkdir()
        config = {"task": "FullBodySquat", "morphology": morph, "hip_force": force, "hip_force_window": [0.45, 0.5]}
        (run / "config.json").write_text(
            json.dumps({"cell": {"morphology": morph, "hip_force": force}, "config": config})
        )
        np.savez(
            run / "mpc_trajectory.npz",
            hip_height=np.linspace(0.94, 0.8, 91),
            cost_over_time=np.arange(1.0, 91.0),
            dt=0.01,
        )
    out = plot_sweep(tmp_path, tmp_path / "fig.png")
    assert out.exists() and out.stat().st_size > 10_000
    with pytest.raises(FileNotFoundError):
        plot_sweep(tmp_path / "muscle_0")  # a run directory, not a sweep
    # the Fig. 7-style cost-over-time figure (which reproduce draws for every MPC sweep) takes
    # the list-valued hip force as a panel axis
    from myomorph.report.mpc import plot_sweep as plot_cost_over_time

    assert plot_cost_over_time(tmp_path, tmp_path / "cost.png").stat().st_size > 10_000
