"""myomorph rl-solve: the first test epoch under the distance threshold."""

import json

import pytest

from myomorph.report.load import load_sweep
from myomorph.cli import main
from myomorph.report import rl_solve


def _run(tmp_path, distances):
    run = tmp_path / "torque_s1"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"run_id": "torque_s1", "seed": 1, "cell": {"morphology": "torque"}}))
    rows = ["step,time,updates,test_final_distance_mean"]
    rows += [f"{(i + 1) * 1000},{(i + 1) * 60.0},{i * 30},{d}" for i, d in enumerate(distances)]
    (run / "metrics.csv").write_text("\n".join(rows) + "\n")
    return run


def test_first_solved_is_the_first_epoch_under_the_threshold(tmp_path):
    run_dir = _run(tmp_path, [0.5, 0.03, 0.019, 0.05, 0.01])
    (run,) = load_sweep(run_dir).runs
    hit = rl_solve.first_solved(run, 0.02)
    assert (hit.step, hit.updates, hit.time, hit.distance) == (3000, 60, 180.0, 0.019)
    assert rl_solve.first_solved(run, 0.005) is None
    with pytest.raises(ValueError, match="distance"):
        rl_solve.first_solved(run, -0.02)


def test_solve_table_names_the_first_solved_and_the_last_epoch(tmp_path, capsys):
    run_dir = _run(tmp_path, [0.5, 0.019, 0.05])
    assert main(["rl-solve", str(run_dir)]) == 0
    row = capsys.readouterr().out.splitlines()[-1]
    assert "2,000, 30, 2.0 min" in row and "3,000, 60, 5.00 cm" in row
    assert "not solved" in rl_solve.solve_table(run_dir, 0.01)[-1]
    assert main(["rl-solve", str(tmp_path / "absent")]) == 2


def test_at_bound_plays_each_runs_last_policy(tmp_path):
    from myomorph.rl import MPOConfig, evaluate, train

    bare = _run(tmp_path, [0.5, 0.019])
    assert rl_solve.solve_table(bare, at_bound=True)[-1].endswith("1.90 cm | - |")
    trained = tmp_path / "trained"
    tiny = dict(parallel=1, sequential=2, actor_sizes=[16], critic_sizes=[16], steps_before_batches=50)
    train("Pendulum-v1", MPOConfig.from_dict(tiny), steps=100, out_dir=trained, test_episodes=1, epoch_steps=100)
    head, _, row = rl_solve.solve_table(trained, at_bound=True)
    assert "actions at a bound (5 episodes)" in head
    share = row.split("|")[-2].strip()
    played = evaluate(trained, episodes=rl_solve.AT_BOUND_EPISODES, seed=0)["at_bound"]
    assert share == f"{100 * played:.1f} %"
