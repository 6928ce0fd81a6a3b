"""OCConfig and MPCConfig: typed, validated, written once, read by specs and the Python API."""

import dataclasses
import inspect

import numpy as np
import pytest

from myomorph.experiments import SpecError, parse_spec
from myomorph.optim import ControlProblem, cmaes, mpc
from myomorph.optim.config import MPCConfig, OCConfig

# The cmaes learner's defaults as they were written before the typed config (an independent
# record: the resolved configs, and so the run ids of every existing run directory, stay the same).
OLD_OC_DEFAULTS = {
    "task": "ArmHillSmoothReach",
    "morphology": "muscle",
    "morphology_kwargs": None,
    "task_kwargs": None,
    "env_kwargs": None,
    "duration": 0.0,
    "c": 0.3,
    "interpolation": "hold",
    "popsize": 36,
    "generations": 100,
    "sigma": 0.2,
    "x0": 0.5,
    "divergence_penalty": 1e6,
    "workers": 0,
    "reset_seed": 0,
}
OLD_MPC_EXTRA = {
    "t_pred": 0.3,
    "knot": 0.1,
    "maxeval": 0,
    "load_mass": 0.0,
    "load_body": "forearm",
    "load_pos": [0.0, 0.0, 0.0],
}


def test_defaults_are_the_learners_former_defaults():
    assert OCConfig.defaults() == OLD_OC_DEFAULTS
    # tail = "plan" (issue 9: MPC closes the loop) changed what an MPC run computes, so its run
    # ids change on purpose: a greedy-window run directory is not resumed as a closed-loop one
    # maxeval_extra = 20 (issue 11) writes the old default budget 2n + 1 + 20 as a field, so a
    # sweep can ask for 2n + 1 + k whatever each cell's n; it is in the run ids from then on
    assert MPCConfig.defaults() == {**OLD_OC_DEFAULTS, **OLD_MPC_EXTRA, "tail": "plan", "maxeval_extra": 20}


def test_every_field_has_a_docstring():
    import ast

    source = inspect.getsource(inspect.getmodule(OCConfig))
    tree = ast.parse(source)
    documented = set()
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for a, b in zip(cls.body, cls.body[1:]):
            if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant):
                documented.add(a.target.id)
    assert {f.name for f in dataclasses.fields(MPCConfig)} <= documented


def test_unknown_keys_and_wrong_types_are_rejected_by_name():
    with pytest.raises(KeyError, match="'popsizee'"):
        OCConfig.from_dict({"popsizee": 3})
    with pytest.raises(TypeError, match="OCConfig.popsize must be an int"):
        OCConfig.from_dict({"popsize": 3.5})
    with pytest.raises(TypeError, match="OCConfig.c must be a number"):
        OCConfig.from_dict({"c": "0.3"})
    with pytest.raises(TypeError, match="MPCConfig.load_pos must be a list of 3 numbers"):
        MPCConfig.from_dict({"load_pos": [0.1, 0.0]})
    with pytest.raises(ValueError, match="c .*must be positive"):
        OCConfig(c=0.0)
    with pytest.raises(ValueError, match="t_pred must be positive"):
        MPCConfig.from_dict({"t_pred": -0.1})
    assert OCConfig.from_dict({"sigma": 1}).sigma == 1.0 and isinstance(OCConfig.from_dict({"sigma": 1}).sigma, float)
    assert MPCConfig.from_dict({"load_pos": [0.17, 0, 0]}).load_pos == (0.17, 0.0, 0.0)


def test_a_spec_is_validated_through_the_config_class():
    text = 'name = "x"\nlearner = "cmaes"\nseeds = [1]\n[grid]\nc = [0.3, -0.1]\n'
    with pytest.raises(SpecError, match=r"the run with c=-0.1: .*c \(the control resolution\) must be positive"):
        parse_spec(text).expand()
    runs = parse_spec(text.replace("-0.1", "0.15")).expand()
    assert runs[1].config == {**OLD_OC_DEFAULTS, "c": 0.15}


def test_the_python_api_takes_its_defaults_from_the_configs():
    assert ControlProblem.__dataclass_fields__["c"].default == OCConfig.c
    opt = inspect.signature(cmaes.optimize).parameters
    assert (opt["generations"].default, opt["popsize"].default, opt["sigma"].default) == (100, 36, 0.2)
    loop = inspect.signature(mpc.closed_loop).parameters
    assert (loop["t_pred"].default, loop["knot"].default) == (MPCConfig.t_pred, MPCConfig.knot)


def test_problem_from_config_and_the_task_episode():
    cfg = OCConfig(morphology="torque", workers=1)
    problem = ControlProblem.from_config(cfg)
    try:
        # duration 0: SmoothReach's 0.9 s episode at the 0.01 s control step, 3 knots of c = 0.3 s
        assert problem.duration == pytest.approx(0.9) and problem.param.steps == 90
        assert problem.dim == 3 * 2
        np.testing.assert_array_equal(problem.param.controls(np.full(6, 0.5))[0], np.zeros((90, 2)))
    finally:
        problem.close()
