"""``myomorph reproduce --plan``: what an output root has left to compute, estimated from the
compute times its finished runs' events record (myomorph.experiments.plan)."""

import json

import pytest

from myomorph.experiments import LEARNERS, load_spec, run_spec
from myomorph.experiments.learners import learner
from myomorph.experiments.plan import compute_seconds, format_plan, plan
from myomorph.rundir import store

SPEC = """
name = "{name}"
learner = "toy-cmaes"
seeds = {seeds}
[base]
function = "sphere"
dim = 2
generations = 3
popsize = 4
"""


def write_spec(tmp_path, name, seeds):
    path = tmp_path / f"{name}-{len(seeds)}.toml"
    path.write_text(SPEC.format(name=name, seeds=seeds))
    return str(path)


def write_events(run_dir, events):
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / store.EVENTS).write_text("".join(json.dumps(e) + "\n" for e in events))


def test_compute_seconds_adds_the_attempts_its_events_record(tmp_path):
    write_events(
        tmp_path / "r",
        [
            {"event": "start", "time": 100.0, "invocation": "a"},
            {"event": "interrupted", "time": 130.0, "invocation": "a"},  # 30 s
            {"event": "start", "time": 200.0, "invocation": "k"},  # killed -9: no closing event
            {"event": "resume", "time": 300.0, "invocation": "b"},
            {"event": "failed", "time": 310.0, "invocation": "b", "wall_s": 10.0},
            {"event": "resume", "time": 400.0, "invocation": "c"},
            {"event": "done", "time": 460.0, "invocation": "c", "wall_s": 59.5},
        ],
    )
    assert compute_seconds(tmp_path / "r") == pytest.approx(99.5)
    write_events(
        tmp_path / "s",
        [
            {"event": "start", "time": 0.0, "invocation": "a"},
            {"event": "done", "time": 50.0, "invocation": "a", "wall_s": 50.0},
            {"event": "restart"},  # discarded: only what follows counts
            {"event": "start", "time": 60.0, "invocation": "b"},
            {"event": "done", "time": 67.0, "invocation": "b", "wall_s": 7.0},
        ],
    )
    assert compute_seconds(tmp_path / "s") == pytest.approx(7.0)
    assert compute_seconds(tmp_path / "none") == 0.0


def test_the_plan_counts_runs_by_state_and_estimates_the_rest_from_finished_ones(tmp_path):
    out = tmp_path / "out"
    first = run_spec(write_spec(tmp_path, "a", [1]), out, backend="serial", log=None)
    assert first.ok
    took = compute_seconds(first.runs[0].dir)
    assert took > 0
    a3, b3 = write_spec(tmp_path, "a", [1, 2, 3]), write_spec(tmp_path, "b", [1, 2, 3])
    (before,) = plan(out, "paper", [a3])
    assert before.counts["pending"] == 2 and before.seconds_left == pytest.approx(2 * took)
    (seed2,) = [r for r in load_spec(a3).expand() if r.seed == 2]
    partial = out / "a" / seed2.run_id  # an attempt interrupted after a quarter of the time
    write_events(
        partial,
        [
            {"event": "start", "time": 0.0, "invocation": "x"},
            {"event": "interrupted", "time": took / 4, "invocation": "x"},
        ],
    )
    (partial / store.METRICS).write_text("generation\n1\n")
    a, b = plan(out, "paper", [a3, b3])
    assert a.counts == {"done": 1, "adopt": 0, "running": 0, "partial": 1, "failed": 0, "pending": 1}
    assert a.seconds_left == pytest.approx(took + 0.75 * took)  # seed 3, and the rest of seed 2
    # b's runs are a's computations: seed 1 is finished there, seeds 2 and 3 are planned there
    assert b.counts["adopt"] == 3 and b.seconds_left == 0.0
    text = format_plan([a, b], out, "paper", workers=2)
    assert "total: 2 runs to compute (3 more adopted)" in text and "on 2 workers" in text


def test_runs_without_a_finished_run_like_them_have_no_estimate(tmp_path):
    (row,) = plan(tmp_path / "empty", "paper", [write_spec(tmp_path, "a", [1, 2])])
    assert row.counts["pending"] == 2 and row.unknown == 2 and row.seconds_left == 0.0
    assert "2 runs without an estimate" in format_plan([row], tmp_path, "paper")


def test_reproduce_plan_prints_the_table_and_computes_nothing(tmp_path, capsys):
    from myomorph.cli import main

    spec = write_spec(tmp_path, "a", [1, 2])
    assert main(["reproduce", "--plan", "--budget", "paper", "--out", str(tmp_path / "out"), "--specs", spec]) == 0
    printed = capsys.readouterr().out
    assert "pending" in printed and "total: 2 runs to compute" in printed
    assert not (tmp_path / "out" / "a").exists()
    assert main(["reproduce", "--plan", "--out", str(tmp_path), "--specs", "no_such_spec"]) == 2
    assert "no_such_spec" in capsys.readouterr().err


@learner(defaults={"steps": 2, "task": "a"})
def _trainer(config: dict, run) -> dict:
    """A trainer-like learner: a config with ``steps`` (and a task)."""
    return {"steps": config["steps"]}


TRAINER_SPEC = """
name = "{name}"
learner = "test-trainer"
seeds = [1]
[base]
task = "{task}"
steps = {steps}
"""


def test_a_trainer_of_a_new_task_is_estimated_by_analogy_per_env_step(tmp_path, monkeypatch):
    monkeypatch.setitem(LEARNERS, "test-trainer", f"{__name__}:_trainer")
    out = tmp_path / "out"
    a = tmp_path / "a.toml"
    a.write_text(TRAINER_SPEC.format(name="a", task="arm", steps=1000))
    (done,) = run_spec(str(a), out, backend="serial", log=None).runs
    write_events(
        done.dir,
        [{"event": "start", "time": 0.0, "invocation": "x"}, {"event": "done", "wall_s": 10.0, "invocation": "x"}],
    )
    b = tmp_path / "b.toml"
    b.write_text(TRAINER_SPEC.format(name="b", task="biped", steps=3000))
    (row,) = plan(out, "paper", [str(b)])
    assert row.by_analogy == 1 and row.unknown == 0 and row.seconds_left == pytest.approx(30.0)
    assert "(1 by analogy)" in format_plan([row], out, "paper") and "by analogy" in format_plan([row], out, "paper")
    c = tmp_path / "c.toml"  # another schedule (another learner): no analogy
    c.write_text(SPEC.format(name="c", seeds=[1]))
    (other,) = plan(out, "paper", [str(c)])
    assert other.unknown == 1 and other.by_analogy == 0
