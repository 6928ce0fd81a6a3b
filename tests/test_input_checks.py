"""Bad input fails at construction with a message naming the parameter (issue: hardening, item 6)."""

import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.morphologies import make_morphology
from myomorph.tasks import Reaching


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"tau_max": "big"}, "tau_max"),
        ({"tau_max": [1.0, 2.0, 3.0]}, "tau_max"),
        ({"tau_max": float("nan")}, "tau_max"),
    ],
)
def test_torque_limits_are_checked(kwargs, word):
    with pytest.raises(ValueError, match=word):
        make_env("ArmReachPrecise", "torque", morphology_kwargs=kwargs)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"f_max": [1, 2]}, "f_max"),
        ({"f_max": "x"}, "f_max"),
        ({"vmax": float("inf")}, "vmax"),
        ({"eps_numerator": 1}, "eps_numerator"),
    ],
)
def test_muscle_parameters_are_checked(kwargs, word):
    with pytest.raises(ValueError, match=word):
        make_morphology("muscle", **kwargs)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"timestep": float("inf")}, "timestep"),
        ({"timestep": -0.001}, "timestep"),
        ({"frame_skip": True}, "frame_skip"),
        ({"frame_skip": 0}, "frame_skip"),
    ],
)
def test_simulation_settings_are_checked(kwargs, word):
    with pytest.raises(ValueError, match=word):
        make_env("ArmReachPrecise", "torque", **kwargs)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"qvel_noise": -1.0}, "qvel_noise"),
        ({"lambda_dist": "x"}, "lambda_dist"),
        ({"lambda_effort": float("nan")}, "lambda_effort"),
        ({"constant": float("nan")}, "constant"),
        ({"reach_distance": 0.0}, "reach_distance"),
    ],
)
def test_reaching_parameters_fail_at_construction(kwargs, word):
    with pytest.raises(ValueError, match=word):
        Reaching(**kwargs)


def test_a_mistyped_reset_option_is_an_error():
    env = make_env("ArmReachPrecise", "torque")
    with pytest.raises(ValueError, match="gaol"):
        env.reset(seed=0, options={"gaol": (0.0, 0.6)})
    env.reset(seed=0, options={"goal": (0.0, 0.6)})  # the right spelling still works


def test_a_complex_action_is_an_error():
    env = make_env("ArmReachPrecise", "torque")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="complex"):
        env.step(np.array([0.1 + 1j, 0.0]))


def test_an_unknown_task_or_morphology_in_a_spec_fails_at_validation():
    from myomorph.experiments import SpecError, parse_spec

    spec = 'name = "x"\nlearner = "cmaes"\nseeds = [1]\n[base]\ntask = "{task}"\nmorphology = "{morph}"\n'
    with pytest.raises(SpecError, match="unknown task 'Flying'"):
        parse_spec(spec.format(task="Flying", morph="torque")).expand()
    with pytest.raises(SpecError, match="no morphology 'wings'"):
        parse_spec(spec.format(task="ArmHillSmoothReach", morph="wings")).expand()
