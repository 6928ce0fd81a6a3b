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


@pytest.mark.parametrize("bad, word", [
    (lambda: AddedMass("forearm", -1.0), "mass"),
    (lambda: ChaoticLoad(cable=0.0), "cable"),
    (lambda: make_env("ArmReachPrecise", "torque", perturbations=[ChaoticLoad(site="foot")]), "foot"),
])
def test_bad_perturbations_are_named(bad, word):
    with pytest.raises(ValueError, match=word):
        bad()


def test_added_mass_on_an_explicit_inertial_matches_mujocos_own_composition():
    """ArmHill's forearm has an explicit <inertial>, so MuJoCo ignores geom masses there; our
    composition must equal what MuJoCo computes when it fuses a welded child body into it."""

    from myomorph.models import arm_hill

    ours = make_env("ArmHillSmoothReach", "torque",
                    perturbations=[AddedMass("forearm", 1.0, pos=(0.3, 0.02, 0.0), radius=0.03)])
    spec = arm_hill().spec()
    spec.compiler.fusestatic = True
    child = spec.body("forearm").add_body()
    child.pos = [0.3, 0.02, 0.0]
    child.ipos = [0.0, 0.0, 0.0]
    child.mass = 1.0
    child.explicitinertial = True
    child.inertia = [0.4 * 1.0 * 0.03 ** 2] * 3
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
