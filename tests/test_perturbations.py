"""Perturbations: added masses and the chaotic load on a cable."""

import gymnasium as gym
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.perturbations import AddedMass, ChaoticLoad, Perturbed, dynamic_load

ARM = "myomorph/ArmReachPrecise-torque-v0"


def test_dynamic_load_adds_mass_at_the_hand():
    base = gym.make(ARM).unwrapped
    env = Perturbed(gym.make(ARM), dynamic_load(1.5))
    fid = base.model.body("forearm").id
    assert env.unwrapped.model.body_mass[fid] == pytest.approx(base.model.body_mass[fid] + 1.5)
    # the centre of mass moves toward the hand (x = 0.5 in the forearm frame)
    assert env.unwrapped.model.body_ipos[fid][0] > base.model.body_ipos[fid][0]
    assert env.spec is None or env.unwrapped.spec is None  # rebuilt, same settings
    _, _, _, trunc, _ = [env.reset(seed=0)] and env.step(np.zeros(2))
    assert not trunc


def test_chaotic_load_hangs_on_a_rope_and_pulls_the_arm():
    env = Perturbed(gym.make(ARM), ChaoticLoad(mass=1.0, cable=0.6))
    env.reset(seed=0)
    u = env.unwrapped
    cable = u.model.tendon("cable").id
    assert u.data.ten_length[cable] == pytest.approx(0.6, abs=1e-9)
    lengths = []
    for k in range(300):
        action = np.array([0.8, 0.8]) if k < 50 else np.zeros(2)
        *_, info = env.step(action)
        assert not info["diverged"]
        lengths.append(u.data.ten_length[cable])
    lengths = np.array(lengths)
    assert lengths.max() < 0.6 * 1.05  # a rope: MuJoCo's soft limit stretches a few per cent at most
    assert lengths.min() < 0.59  # and goes slack while the ball swings
    free = make_env("ArmReachPrecise", "torque")
    free.reset(seed=0)
    for k in range(300):
        free.step(np.array([0.8, 0.8]) if k < 50 else np.zeros(2))
    assert np.abs(free.data.qpos[:2] - u.data.qpos[:2]).max() > 0.05  # the load changed the motion


def test_perturbed_keeps_the_time_limit_and_task():
    env = Perturbed(gym.make(ARM, task_kwargs={"reach_bonus": 0.0}), ChaoticLoad())
    assert isinstance(env.env, gym.wrappers.TimeLimit)
    assert env.unwrapped.task.name == "ArmReachPrecise"


@pytest.mark.parametrize(
    "bad, word",
    [
        (lambda: AddedMass("forearm", -1.0), "mass"),
        (lambda: ChaoticLoad(cable=0.0), "cable"),
        (lambda: make_env("ArmReachPrecise", "torque", perturbations=[ChaoticLoad(site="foot")]), "foot"),
    ],
)
def test_bad_perturbations_are_named(bad, word):
    with pytest.raises(ValueError, match=word):
        bad()


def test_added_mass_on_an_explicit_inertial_matches_mujocos_own_composition():
    """ArmHill's forearm has an explicit <inertial>, so MuJoCo ignores geom masses there; our
    composition must equal what MuJoCo computes when it fuses a welded child body into it."""

    from myomorph.models import arm_hill

    ours = make_env(
        "ArmHillSmoothReach", "torque", perturbations=[AddedMass("forearm", 1.0, pos=(0.3, 0.02, 0.0), radius=0.03)]
    )
    spec = arm_hill().spec()
    spec.compiler.fusestatic = True
    child = spec.body("forearm").add_body()
    child.pos = [0.3, 0.02, 0.0]
    child.ipos = [0.0, 0.0, 0.0]
    child.mass = 1.0
    child.explicitinertial = True
    child.inertia = [0.4 * 1.0 * 0.03**2] * 3
    fused = spec.compile()
    a, b = ours.model.body("forearm"), fused.body("forearm")
    assert a.mass[0] == pytest.approx(b.mass[0])
    np.testing.assert_allclose(a.ipos, b.ipos, atol=1e-12)
    np.testing.assert_allclose(np.sort(a.inertia), np.sort(b.inertia), rtol=1e-9)
    # and the load changes the plant's motion
    base = make_env("ArmHillSmoothReach", "torque")
    for env in (ours, base):
        env.reset(seed=0)
        for _ in range(30):
            env.step(np.array([0.8, 0.5]))
    assert abs(ours.data.qpos[0] - base.data.qpos[0]) > 1e-3


# --- random forces ---------------------------------------------------------------------------
from myomorph.models import biped  # noqa: E402
from myomorph.perturbations import RandomForces  # noqa: E402
from myomorph.tasks.hopping import Hopping  # noqa: E402


def _biped(task=None):
    from myomorph.envs.base import MorphologyEnv

    return MorphologyEnv(biped(), "torque", task or Hopping(), morphology_kwargs={"tau_max": 600.0})


def _run(env, steps, action):
    forces, qpos = [], []
    for _ in range(steps):
        u = env.unwrapped
        env.step(action)
        forces.append(env.drivers[0].force.copy())
        assert not np.any(u.data.qfrc_applied)  # removed after the step
        qpos.append(u.data.qpos.copy())
    return np.array(forces), np.array(qpos)


def test_random_forces_choose_dofs_by_name_prefix_and_root():
    env = _biped()
    model = env.model
    dofs = RandomForces(joints=("hip", "knee", "ankle")).dofs(model, env.body.joints)
    expected = [model.joint(j).dofadr[0] for j in ("hip_r", "hip_l", "knee_r", "knee_l", "ankle_r", "ankle_l")]
    assert sorted(dofs) == sorted(expected)  # the knee slides (knee_tx_*) are not "knee_" + side
    assert "knee_tx_r" not in [model.joint(j).name for j in range(model.njnt) if model.jnt_dofadr[j] in dofs]
    root = RandomForces(joints=("hip_r",), root=True).dofs(model, env.body.joints)
    names = ("hip_r", "pelvis_ty", "pelvis_tx", "pelvis_tilt")
    assert sorted(root) == sorted([model.joint(j).dofadr[0] for j in names])
    assert len(RandomForces().dofs(model, env.body.joints)) == 7  # default: the controlled joints


def test_random_forces_are_reproducible_and_leave_the_env_stream_alone():
    action = np.zeros(7)
    a = Perturbed(_biped(), RandomForces(p=0.3, sigma=50.0, joints=("hip", "knee", "ankle")))
    b = Perturbed(_biped(), RandomForces(p=0.3, sigma=50.0, joints=("hip", "knee", "ankle")))
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    fa, qa = _run(a, 30, action)
    fb, qb = _run(b, 30, action)
    assert np.array_equal(fa, fb) and np.array_equal(qa, qb)
    assert np.any(fa)
    # the initial state is the unperturbed env's for the same seed (the env's stream is untouched)
    plain = _biped()
    op, _ = plain.reset(seed=11)
    assert np.array_equal(op, oa)
    b.reset(seed=12)
    fc, _ = _run(b, 30, action)
    assert not np.array_equal(fa, fc)
    # reseeding with the same seed replays the same pushes
    a.reset(seed=11)
    fa2, _ = _run(a, 30, action)
    assert np.array_equal(fa, fa2)


def test_random_forces_push_with_probability_p_and_spread_sigma():
    """Over n control steps the push count is Binomial(n, p) and each component N(0, sigma^2)."""
    env = Perturbed(gym.make(ARM), RandomForces(p=0.05, sigma=2.0))
    env.reset(seed=0)
    driver = env.drivers[0]
    n, pushed = 4000, []
    for k in range(n):
        if k % 400 == 0:
            env.reset()
        env.step(np.zeros(2))
        if np.any(driver.force):
            pushed.append(driver.force.copy())
    assert driver.steps == n and driver.pushes == len(pushed)
    assert abs(len(pushed) - 0.05 * n) < 4 * np.sqrt(n * 0.05 * 0.95)
    components = np.concatenate(pushed)
    assert np.std(components) == pytest.approx(2.0, rel=0.15)
    assert abs(np.mean(components)) < 4 * 2.0 / np.sqrt(components.size)


def test_random_forces_act_through_qfrc_applied_during_the_step():
    """p = 1 on the arm's shoulder: the step equals an unperturbed step with that qfrc_applied."""
    env = Perturbed(gym.make(ARM), RandomForces(p=1.0, sigma=5.0, joints=("shoulder",)))
    env.reset(seed=1)
    u = env.unwrapped
    twin = make_env("ArmReachPrecise", "torque")
    twin.reset(seed=1)
    twin.set_sim_state(u.get_sim_state())
    env.step(np.array([0.1, -0.2]))
    force = env.drivers[0].force
    assert force.shape == (1,) and force[0] != 0.0
    twin.data.qfrc_applied[u.model.joint("shoulder").dofadr[0]] = force[0]
    twin.step(np.array([0.1, -0.2]))
    assert np.array_equal(twin.data.qpos, u.data.qpos)
    assert not np.any(u.data.qfrc_applied)


@pytest.mark.parametrize(
    "bad, word",
    [
        (lambda: RandomForces(p=1.5), "p must"),
        (lambda: RandomForces(sigma=-1.0), "sigma"),
        (lambda: RandomForces(joints="hip"), "joints"),
        (lambda: Perturbed(gym.make(ARM), RandomForces(joints=("wrist",))), "wrist"),
        (lambda: Perturbed(gym.make(ARM), RandomForces(root=True)), "root"),
        (lambda: make_env("ArmReachPrecise", "torque", perturbations=[RandomForces()]), "Perturbed"),
    ],
)
def test_bad_random_forces_are_named(bad, word):
    with pytest.raises(ValueError, match=word):
        bad()
