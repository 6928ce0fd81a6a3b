"""The arm's study variants: MPO schedule presets, the jerk-weight spec, chaotic-load sweeps."""

import pytest

from myomorph.envs import agent_preset
from myomorph.experiments.spec import available_specs, load_spec
from myomorph.rl.config import MPOConfig
from myomorph.experiments.adapters.mpo import MPO_DEFAULTS, training_config


def test_released_code_preset_is_the_papers_rates_with_the_released_schedule():
    for morph in ("muscle", "torque", "pd"):
        paper, released = (agent_preset("ArmReachPrecise", morph, p) for p in ("paper", "released-code"))
        assert {k: released[k] for k in paper} == paper
        assert (released["batch_size"], released["steps_between_batches"], released["batch_iterations"]) == (
            256,
            1000,
            30,
        )
    cfg = training_config(
        dict(
            MPO_DEFAULTS,
            task="ArmReachPrecise",
            morphology="muscle",
            agent_preset="released-code",
            agent={"batch_size": 128},
        )
    )
    agent = MPOConfig.from_dict(cfg["agent"])  # the spec's agent table wins over the preset
    assert agent.batch_size == 128 and agent.steps_between_batches == 1000 and agent.batch_iterations == 30
    # updates per env step: Table 4's schedule 50 / 50 = 1, the released one 30 / 1000
    table4 = MPOConfig()
    assert table4.batch_iterations / table4.steps_between_batches == 1.0
    assert agent.batch_iterations / agent.steps_between_batches == pytest.approx(0.03)


def test_every_rl_spec_names_its_preset():
    for name in available_specs():
        spec = load_spec(name)
        if spec.learner == "mpo":
            assert spec.base.get("agent_preset") in ("paper", "paper-table", "released-code"), name


def test_jerk_weight_spec():
    runs = load_spec("jerk_weight").expand()
    assert sorted({r.config["task_kwargs"]["w_jerk"] for r in runs}) == [1e-7, 1e-6, 1e-5]
    assert {r.config["morphology"] for r in runs} == {"muscle", "torque"}


@pytest.mark.parametrize(
    "name, masses", [("actuators_30nm", [0.5, 1.0, 1.5, 2.0]), ("actuators_60nm", [1.0, 2.0, 3.0, 4.0])]
)
def test_chaotic_load_sweeps(name, masses):
    run = load_spec(name).expand()[0]
    assert [r["mass"] for r in run.config["robustness"]] == masses
    assert all(r["kind"] == "chaotic" for r in run.config["robustness"])
    assert run.config["robustness_goals"] == 10


def test_robustness_figure_checks_the_goal_count(tmp_path):
    from myomorph.report.robustness import plot_sweep

    with pytest.raises(ValueError, match="goals"):
        plot_sweep(tmp_path, goals=0)


def test_muscle_curve_figure(tmp_path):
    import mujoco
    import numpy as np

    from myomorph.report.muscle_curves import curve_data, plot_muscle_curves

    d = curve_data()
    # the engine curves are MuJoCo's own: mju_muscleGain / mju_muscleBias with range (0, 1),
    # length range (0, 1) (so L = length), force 1, lmin 0.5, lmax 1.6, vmax 1.5, fpmax 1.3, fvmax 1.2
    prm = np.array([0.0, 1.0, 1.0, 200.0, 0.5, 1.6, 1.5, 1.3, 1.2])
    lr = np.array([0.0, 1.0])
    for i in range(0, len(d["L"]), 25):
        assert -mujoco.mju_muscleGain(d["L"][i], 0.0, lr, 1.0, prm) == pytest.approx(d["fl_engine"][i], abs=1e-12)
        assert -mujoco.mju_muscleBias(d["L"][i], lr, 1.0, prm) == pytest.approx(d["fp_engine"][i], abs=1e-12)
    assert d["fv"][np.argmin(abs(d["V"]))] == pytest.approx(1.0, abs=1e-2)
    path = plot_muscle_curves(tmp_path / "c.png")
    assert path.stat().st_size > 10_000


def test_hpo_figures_from_hpo_json(tmp_path):
    import json

    import numpy as np

    from myomorph.report.hpo import plot_hpo, relative_scores

    rng = np.random.default_rng(0)
    its = []
    for k in range(7):
        sets = [
            {"agent.lr_actor": float(10 ** rng.uniform(-4, -2)), "agent.clip_actor": float(10 ** rng.uniform(-7, -4))}
            for _ in range(6)
        ]
        scores = [float(-2000 + 100 * k + rng.normal(0, 50)) for _ in sets]
        scores[0] = None if k == 0 else scores[0]  # a failed run
        its.append({"iteration": k, "sets": sets, "scores": scores, "complete": True})
    best = max(s for it in its for s in it["scores"] if s is not None)
    (tmp_path / "hpo.json").write_text(json.dumps({"iterations": its, "best": {"score": best, "set": {}}}))
    worst, top = relative_scores(json.loads((tmp_path / "hpo.json").read_text()))
    assert top == best and worst == min(s for it in its for s in it["scores"] if s is not None)
    paths = plot_hpo(tmp_path)
    assert [p.name for p in paths] == ["hpo_histograms.png", "hpo_radar.png"]
    assert all(p.stat().st_size > 5000 for p in paths)
    with pytest.raises(FileNotFoundError, match="hpo.json"):
        plot_hpo(tmp_path / "none")
