"""Joint-actuated morphologies leave out the body's inert tendons: the same motion, bit for bit."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.models.base import drop_inert_tendons, inert_tendons
from myomorph.models.full_body import full_body

CASES = [
    ("ArmHillSmoothReach", "torque"),
    ("ArmHillSmoothReach", "pd"),
    ("ArmHillBallHit", "torque"),
    ("FullBodySquat", "torque"),
]


def _rollout(env, actions):
    """Every observation and reward of a fixed action sequence, then the env's full state."""
    env.reset(seed=3)
    steps = [env.step(a)[:2] for a in actions]  # none of the CASES ends within the 60 steps
    return [np.array([np.append(obs, reward) for obs, reward in steps]), env.unwrapped.get_sim_state()]


@pytest.mark.parametrize(("task", "morphology"), CASES)
def test_joint_morphologies_move_alike_without_the_tendons(task, morphology, monkeypatch):
    lean = make_env(task=task, morphology=morphology)
    assert not lean.unwrapped.morphology.reads_tendons
    assert lean.unwrapped.model.ntendon == 0
    monkeypatch.setattr(type(lean.unwrapped.morphology), "reads_tendons", True)
    full = make_env(task=task, morphology=morphology)
    assert full.unwrapped.model.ntendon > 0
    actions = np.random.default_rng(0).uniform(-1, 1, (60, lean.action_space.shape[0]))
    (steps_lean, state_lean), (steps_full, state_full) = _rollout(lean, actions), _rollout(full, actions)
    np.testing.assert_array_equal(steps_lean, steps_full)
    assert state_lean.keys() == state_full.keys()
    for key in state_lean:
        np.testing.assert_array_equal(state_lean[key], state_full[key])


def test_tendon_driven_morphologies_keep_theirs():
    env = make_env(task="ArmHillSmoothReach", morphology="muscle").unwrapped
    assert env.morphology.reads_tendons and env.model.ntendon == 6
    assert make_env(task="ArmHillSmoothReach", morphology="muscle-const-r").unwrapped.model.ntendon == 6


def test_a_tendon_that_acts_or_is_read_is_not_inert():
    spec = full_body().spec()
    model = spec.compile()
    assert inert_tendons(model) == list(range(model.ntendon))  # the bare body: muscle paths only
    first, second, third, fourth, fifth = (spec.tendons[i] for i in range(5))
    first.stiffness = np.full_like(np.asarray(first.stiffness), 10.0)
    fifth.damping = [0.0, 1.0, 0.0]  # a polynomial damper only (MjModel.tendon_dampingpoly)
    second.limited, second.range = mujoco.mjtLimited.mjLIMITED_TRUE, [0.0, 1.0]
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_TENDONPOS, objtype=mujoco.mjtObj.mjOBJ_TENDON, objname=third.name)
    act = spec.add_actuator()
    act.trntype, act.target = mujoco.mjtTrn.mjTRN_TENDON, fourth.name
    kept = {first.name, second.name, third.name, fourth.name, fifth.name}
    assert set(inert_tendons(spec.compile())) == set(range(5, model.ntendon))
    assert drop_inert_tendons(spec) == model.ntendon - 5
    compiled = spec.compile()
    assert {compiled.tendon(i).name for i in range(compiled.ntendon)} == kept
