"""Spec parsing, validation errors, expansion into runs, run ids, the learner registry."""

import pytest

from myomorph.experiments import (
    LEARNERS,
    LearnerError,
    SpecError,
    available_specs,
    get_learner,
    load_spec,
    parse_spec,
    register_learner,
)
from myomorph.experiments.learners import learner
from myomorph.experiments.spec import run_id

GOOD = """
name = "demo"
description = "a demo"
learner = "toy-cmaes"
seeds = [1, 2, 3]
[base]
dim = 3
generations = 5
[grid]
function = ["sphere", "rosenbrock"]
sigma0 = [0.1, 0.5]
[quick]
generations = 2
seeds = [1]
sigma0 = [0.2]
[report]
metrics = ["best_cost"]
lines = "function"
panels = ["sigma0"]
"""


def test_expand_grid_times_seeds():
    spec = parse_spec(GOOD, "demo.toml")
    runs = spec.expand()
    assert len(runs) == 2 * 2 * 3
    assert [r.seed for r in runs[:4]] == [1, 1, 1, 1]  # seed-major
    first = runs[0]
    assert first.cell == {"function": "sphere", "sigma0": 0.1}
    assert first.config["dim"] == 3 and first.config["generations"] == 5
    assert first.config["popsize"] == 8  # learner default filled in
    assert first.run_id.startswith("sphere_0.1_s1-")
    assert len({r.run_id for r in runs}) == len(runs)


def test_quick_overrides():
    spec = parse_spec(GOOD, "demo.toml")
    quick = spec.expand(quick=True)
    assert len(quick) == 2 * 1 * 1
    assert {r.config["generations"] for r in quick} == {2}
    assert {r.cell["sigma0"] for r in quick} == {0.2}
    assert spec.sweep_name(True) == "demo-quick"
    full_ids = {r.run_id for r in spec.expand()}
    assert not full_ids & {r.run_id for r in quick}


def test_run_id_is_deterministic_and_depends_on_everything():
    a = run_id("toy-cmaes", {"x": 1.0, "y": "a"}, 1, {"y": "a"})
    assert a == run_id("toy-cmaes", {"y": "a", "x": 1.0}, 1, {"y": "a"})  # key order
    assert a != run_id("toy-cmaes", {"x": 1.0, "y": "a"}, 2, {"y": "a"})
    assert a != run_id("toy-cmaes", {"x": 2.0, "y": "a"}, 1, {"y": "a"})
    assert a != run_id("cmaes", {"x": 1.0, "y": "a"}, 1, {"y": "a"})
    assert parse_spec(GOOD).expand()[0].run_id == parse_spec(GOOD).expand()[0].run_id


def test_int_given_for_float_is_normalised():
    text = GOOD.replace("sigma0 = [0.1, 0.5]", "sigma0 = [1, 0.5]")
    runs = parse_spec(text).expand()
    assert runs[0].config["sigma0"] == 1.0 and isinstance(runs[0].config["sigma0"], float)
    same = parse_spec(GOOD.replace("sigma0 = [0.1, 0.5]", "sigma0 = [1.0, 0.5]")).expand()
    assert runs[0].run_id == same[0].run_id


@pytest.mark.parametrize(
    "text, needle",
    [
        (GOOD.replace("seeds = [1, 2, 3]", "seed = [1]"), "top level: unknown key 'seed'"),
        (GOOD.replace('name = "demo"\n', ""), "missing required key 'name'"),
        (GOOD.replace('name = "demo"', 'name = "a b"'), "name"),
        (GOOD.replace("seeds = [1, 2, 3]", 'seeds = [1, "2"]'), "seeds[1]: expected an integer"),
        (GOOD.replace("seeds = [1, 2, 3]", "seeds = []"), "seeds: expected a non-empty array"),
        (GOOD.replace("seeds = [1, 2, 3]", "seeds = [1, 1]"), "repeated seeds"),
        (GOOD.replace("seeds = [1, 2, 3]", "seeds = [1, -2]"), "seeds[1]: seeds must be >= 0"),
        (GOOD.replace("sigma0 = [0.1, 0.5]", "sigma0 = 0.1"), "[grid].sigma0: expected a non-empty"),
        (GOOD.replace("sigma0 = [0.1, 0.5]", "sigma0 = [0.1, 0.1]"), "[grid].sigma0: repeated"),
        (GOOD.replace("dim = 3", 'dim = 3\nfunction = "sphere"'), "[grid].function: also set"),
        (GOOD.replace("[report]", '[report]\ncolour = "red"'), "[report].colour: unknown key"),
        (GOOD.replace('lines = "function"', 'lines = "morphology"'), "[report].lines"),
        (GOOD.replace('panels = ["sigma0"]', 'panels = "sigma0"'), "[report].panels: expected"),
        (GOOD.replace("[base]", "base = 3\n[base2]"), "unknown key 'base2'"),
        (GOOD.replace("dim = 3", "dim = 3\nwhen = 1979-05-27"), "[base].when: dates"),
        ("name = [", "invalid TOML"),
    ],
)
def test_structural_errors_name_the_key(text, needle):
    with pytest.raises(SpecError) as info:
        parse_spec(text, "bad.toml")
    assert needle in str(info.value)
    assert str(info.value).startswith("bad.toml")


@pytest.mark.parametrize(
    "text, needle",
    [
        (GOOD.replace("dim = 3", "dimm = 3"), "[base].dimm: unknown key 'dimm' for learner"),
        (GOOD.replace("dim = 3", 'dim = "three"'), "[base].dim: expected integer like 4, got string"),
        (GOOD.replace("dim = 3", "dim = 3.5"), "[base].dim: expected integer"),
        (GOOD.replace("sigma0 = [0.1, 0.5]", 'sigma0 = [0.1, "x"]'), "[grid].sigma0[1]: expected float"),
        (GOOD.replace("generations = 2", "generatons = 2"), "[quick].generatons: unknown key"),
        (GOOD.replace("sigma0 = [0.2]", 'sigma0 = ["a"]'), "[quick].sigma0[0]: expected float"),
        (GOOD.replace("[grid]", "[grid]\nsleepy = [1]"), "[grid].sleepy: unknown key"),
    ],
)
def test_config_errors_against_learner_defaults(text, needle):
    spec = parse_spec(text, "bad.toml")
    with pytest.raises(SpecError) as info:
        spec.expand()  # checked even when not quick
    assert needle in str(info.value)


def test_unknown_learner_is_a_clear_error():
    spec = parse_spec(GOOD.replace('learner = "toy-cmaes"', 'learner = "nosuch"'))
    with pytest.raises(LearnerError, match="unknown learner 'nosuch'"):
        spec.expand()
    with pytest.raises(LearnerError, match="known: .*toy-cmaes"):
        get_learner("nosuch")


def test_unimportable_lazy_learner_names_it(monkeypatch):
    monkeypatch.setitem(LEARNERS, "ghost", "myomorph.no_such_module:run")
    with pytest.raises(LearnerError, match="learner 'ghost': cannot import 'myomorph.no_such_module'"):
        get_learner("ghost")
    with pytest.raises(LearnerError, match="has no function 'nope'"):
        get_learner("myomorph.experiments.toy:nope")


def test_table_entries_for_the_real_learners():
    assert LEARNERS["cmaes"] == "myomorph.experiments.adapters.cmaes:run_cmaes"
    assert LEARNERS["mpc"] == "myomorph.experiments.adapters.mpc:run_mpc"
    assert LEARNERS["mpo"] == "myomorph.experiments.adapters.mpo:run_mpo"
    from myomorph.optim.config import MPCConfig, OCConfig

    assert get_learner("cmaes").config is OCConfig and get_learner("mpc").config is MPCConfig


def const(config, run):
    return {"v": 1}


def test_the_table_is_the_one_registration_path(monkeypatch):
    annotated = learner(report={"metrics": ["v"]})(lambda config, run: {})
    assert annotated.report_defaults == {"metrics": ["v"]}
    with pytest.raises(LearnerError, match="unknown learner 'test-const'"):
        get_learner("test-const")  # a decorator registers nothing
    with pytest.raises(LearnerError, match="add 'test-const'"):
        register_learner("test-const")(const)
    monkeypatch.setitem(LEARNERS, "test-const", f"{__name__}:const")
    assert register_learner("test-const")(const) is const
    assert get_learner("test-const") is const
    fn = get_learner("myomorph.experiments.toy:run_toy_cmaes")
    assert fn is get_learner("toy-cmaes")
    spec = parse_spec(GOOD.replace('learner = "toy-cmaes"', 'learner = "test-const"'))
    runs = spec.expand()  # a learner without defaults takes the config as written
    assert runs[0].config == {"dim": 3, "generations": 5, "function": "sphere", "sigma0": 0.1}


def test_load_by_name_and_by_path(tmp_path):
    assert "toy" in available_specs()
    toy = load_spec("toy")
    assert toy.name == "toy" and toy.learner == "toy-cmaes"
    path = tmp_path / "demo.toml"
    path.write_text(GOOD)
    assert load_spec(path).name == "demo"
    assert load_spec(str(path)).source == str(path)
    with pytest.raises(SpecError, match="no spec file 'nosuch'.*shipped: .*toy"):
        load_spec("nosuch")


def test_run_ids_change_with_the_bodys_defaults(monkeypatch):
    # a body's defaults (torque limits, the muscle rule) shape the results, so they are part of
    # the run id: changing them makes new runs instead of reusing finished ones
    import dataclasses

    from myomorph.envs import TASKS

    before = {r.run_id for r in load_spec("main_smooth_reach").expand()}
    entry = TASKS["ArmHillSmoothReach"]
    defaults = {**entry.morphology_defaults, "torque": {"tau_max": (1.0, 1.0)}}
    monkeypatch.setitem(TASKS, "ArmHillSmoothReach", dataclasses.replace(entry, morphology_defaults=defaults))
    after = {r.run_id for r in load_spec("main_smooth_reach").expand()}
    changed = before ^ after
    assert changed and all(rid.startswith("torque") for rid in changed)


def test_run_id_labels_keep_the_sign_of_negative_values():
    def label(cell):
        return run_id("mpc", {"x": 1}, 1, cell).rsplit("-", 1)[0]

    assert label({"hip_force": [600.0, 0.0, 0.0]}) == "600.0-0.0-0.0_s1"  # as before
    assert label({"hip_force": [-600.0, 0.0, 0.0]}) == "m600.0-0.0-0.0_s1"  # was "600.0-0.0-0.0_s1"
    assert label({"sigma": -0.5, "morphology": "muscle"}) == "m0.5_muscle_s1"
    assert label({"task_kwargs": {"w_jerk": 1e-6}}) == "w-jerk-1e-06_s1"  # tables as before


def test_every_medium_mpo_run_has_the_env_layout_its_budget_was_chosen_on():
    """The medium RL budgets were sized by updates and wall time in rl_precise_solve (one env
    process of 10 sequential envs, one torch thread): a medium table without that ``agent``
    falls back to MPOConfig's paper layout (20 processes x 10 envs, all torch threads), whose
    runs and run time differ (two such runs on 2 cores oversubscribe them)."""
    layouts = {}
    for name in available_specs():
        spec = load_spec(name)
        if spec.learner != "mpo" or not spec.medium:
            continue
        for run in spec.expand(budget="medium"):
            agent = run.config.get("agent") or {}
            layouts[name] = (agent.get("parallel"), agent.get("sequential"), agent.get("torch_threads"))
            assert layouts[name] == (1, 10, 1), (name, run.run_id, agent)
    assert {"fig3_rl_reaching", "fig8_robustness", "timestep_ablation", "rl_precise_solve"} <= layouts.keys()
