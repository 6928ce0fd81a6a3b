"""The mpo learner on the experiment runner, with the fixed-goal robustness evaluation."""

import json

import numpy as np
import pytest

from myomorph.experiments import SpecError, parse_spec, run_spec
from myomorph.rl import robustness
from myomorph.rundir.context import read_checkpoint
from myomorph.experiments.adapters.mpo import MPO_DEFAULTS, training_config

SPEC = """
name = "mpo_test"
learner = "mpo"
seeds = [1]
[base]
task = "ArmReachPrecise"
morphology = "torque"
agent_preset = "paper"
steps = 400
epoch_steps = 200
test_episodes = 1
agent = { parallel = 1, sequential = 1, steps_before_batches = 200, steps_between_batches = 50, batch_iterations = 2, batch_size = 16, torch_threads = 1 }
robustness = [{ kind = "dynamic", mass = 1.5 }, { kind = "chaotic", mass = 1.0 }]
robustness_goals = 2
"""


def test_mpo_learner_trains_reports_and_evaluates_loads(tmp_path, capsys):
    result = run_spec(parse_spec(SPEC), tmp_path, backend="serial", log=None)
    assert result.ok, result
    run_dir = result.runs[0].dir
    # a sweep's MPO run shows its progress: the runner's line, the last epoch always
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith(f"[{result.runs[0].run_id}]")]
    # the last epoch with its rate: the trainer starts the line's clock as it starts training
    assert lines[-1].startswith(f"[{result.runs[0].run_id}] 400/400 (100%) ") and "step/s ETA" in lines[-1]
    res = json.loads((run_dir / "result.json").read_text())
    assert res["steps"] == 400 and np.isfinite(res["test_return_mean"])
    assert set(res["robustness"]) == {"none", "dynamic 1.5 kg", "chaotic 1.0 kg"}
    assert (run_dir / "metrics.csv").read_text().startswith("step,")
    assert len((run_dir / "metrics.csv").read_text().splitlines()) == 3  # header + 2 epochs
    assert not (run_dir / "mpo").exists() and (run_dir / "checkpoint.pkl").exists()
    # a sweep's run never trains on (its steps are in its id): the final checkpoint has no replay
    assert "replay" not in read_checkpoint(run_dir / "checkpoint.pkl")["state"]["agent"]
    assert res["robustness_policy"] == {"policy": "last"}  # the default: the latest policy
    rollouts = robustness.load(run_dir / "robustness.npz")
    assert [r.name for r in rollouts] == ["none", "dynamic 1.5 kg", "chaotic 1.0 kg"]
    np.testing.assert_array_equal(rollouts[0].goals, robustness.fixed_goals(2))
    # the same goals, another load: the paths differ
    assert not np.allclose(rollouts[0].hand, rollouts[2].hand)
    from myomorph.experiments.reproduce import draw_study_figures

    # the claims page draws the Fig. 8 figure for a sweep with robustness evaluations (only)
    (figure,) = draw_study_figures(tmp_path / "mpo_test")
    assert figure == tmp_path / "mpo_test" / "report" / "robustness.png" and figure.stat().st_size > 0


def test_reset_with_a_goal_fixes_it():
    import gymnasium as gym

    env = gym.make("myomorph/ArmReachPrecise-muscle-v0")
    obs, _ = env.reset(seed=0, options={"goal": (0.1, 0.6)})
    np.testing.assert_array_equal(env.unwrapped.task.goal, [0.1, 0.6, 0.0])
    layout = dict(env.unwrapped.obs_layout)
    np.testing.assert_array_equal(obs[layout["goal_position"]], [0.1, 0.6, 0.0])
    with pytest.raises(ValueError, match="goal"):
        env.reset(options={"goal": (1.0,)})


@pytest.mark.parametrize(
    "changes, word",
    [
        ({"env_id": "Pendulum-v1", "task": "ArmReachPrecise", "morphology": "torque"}, "either"),
        ({}, "no env"),
        ({"task": "ArmReachPrecise", "morphology": "torque", "agent_preset": "tonic"}, "agent_preset"),
    ],
)
def test_bad_mpo_configs_are_named(changes, word):
    with pytest.raises(ValueError, match=word):
        training_config({**MPO_DEFAULTS, **changes})


def test_paper_presets_pick_the_morphology_settings():
    muscle = training_config(
        {**MPO_DEFAULTS, "task": "ArmReachPrecise", "morphology": "muscle", "agent_preset": "paper"}
    )
    pd = training_config({**MPO_DEFAULTS, "env_id": "myomorph/ArmReachPrecise-pd-v0", "agent_preset": "paper"})
    assert muscle["agent"]["lr_actor"] == 3e-4 and pd["agent"]["lr_actor"] == 1e-3


def test_the_robustness_evaluation_can_read_the_best_epochs_policy(tmp_path):
    """robustness_policy = "best": the policy of the epoch with the best test return (the
    paper's choice), adopted with the training from a sweep that evaluated the last one; a run
    without policy_best.pt falls back to the last policy and says so."""
    first = run_spec(parse_spec(SPEC), tmp_path, backend="serial", log=None)
    best_spec = SPEC.replace('name = "mpo_test"', 'name = "mpo_best"') + 'robustness_policy = "best"\n'
    runs = parse_spec(best_spec).expand()
    assert runs[0].config["robustness_policy"] == "best"
    assert "robustness_policy" not in parse_spec(SPEC).expand()[0].config  # unset: not in the config (id)
    second = run_spec(parse_spec(best_spec), tmp_path, backend="serial", log=None)
    assert second.ok
    run_dir = second.runs[0].dir
    res = json.loads((run_dir / "result.json").read_text())
    choice = res["robustness_policy"]
    assert choice["policy"] == "best" and choice["epoch"] in (1, 2) and choice["since_epoch"] == 1
    rows = (first.runs[0].dir / "metrics.csv").read_text().splitlines()
    header = rows[0].split(",")
    returns = [float(r.split(",")[header.index("test_return_mean")]) for r in rows[1:]]
    assert choice["test_return_mean"] == max(returns)
    assert choice["epoch"] == 1 + returns.index(max(returns))
    (run_dir / "policy_best.pt").unlink()
    assert robustness.policy_choice(run_dir, "best") == {
        "policy": "last",
        "asked": "best",
        "reason": "the run has no policy_best.pt (trained before it was kept)",
    }
    with pytest.raises(SpecError, match="robustness_policy"):
        parse_spec(SPEC + "robustness_policy = 3\n").expand()
