"""The runner: run directories, skipping, seeds, failures, crashes, locks, sweep.json."""

import json
import os

import pytest

from myomorph.experiments import RunContext, run_spec
from myomorph.experiments.runner import execute_run
from myomorph.experiments.store import RunLock, is_locked, read_events, run_status

SPEC = """
name = "t"
learner = "toy-cmaes"
seeds = [1, 2]
[base]
dim = 3
generations = 6
[grid]
function = ["sphere", "rosenbrock"]
"""


def write_spec(tmp_path, text=SPEC, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def results(sweep_dir):
    return {p.parent.name: p.read_text() for p in sorted(sweep_dir.glob("*/result.json"))}


def completions(run_dir):
    path = run_dir / "completions.log"
    return path.read_text().splitlines() if path.exists() else []


def test_serial_sweep_writes_run_directories(tmp_path):
    res = run_spec(write_spec(tmp_path), tmp_path / "out", backend="serial", log=None)
    assert res.ok and res.counts["done"] == 4 and res.dir == tmp_path / "out" / "t"
    run = res.runs[0]
    files = {p.name for p in run.dir.iterdir()}
    assert {"config.json", "versions.json", "metrics.csv", "checkpoint.pkl", "result.json", "events.jsonl"} <= files
    config = json.loads((run.dir / "config.json").read_text())
    assert config["seed"] == run.seed and config["config"]["generations"] == 6
    assert config["cell"] == run.cell and config["learner"] == "toy-cmaes"
    versions = json.loads((run.dir / "versions.json").read_text())
    assert {"python", "platform", "numpy", "cma", "myomorph"} <= set(versions)
    sweep = json.loads((res.dir / "sweep.json").read_text())
    assert [r["status"] for r in sweep["runs"]] == ["done"] * 4
    assert sweep["report"]["metrics"] == ["best_cost"]  # the learner's report defaults
    assert (res.dir / "spec.toml").read_text() == SPEC


def test_finished_runs_are_skipped(tmp_path):
    spec = write_spec(tmp_path)
    first = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    before = results(first.dir)
    lines = []
    again = run_spec(spec, tmp_path / "out", backend="serial", log=lines.append)
    assert again.ok and results(again.dir) == before
    assert "4 skipped, 0 to compute" in lines[0]
    for run in again.runs:
        assert len(completions(run.dir)) == 1
        assert [e["event"] for e in read_events(run.dir)] == ["start", "done"]


def test_same_seed_same_numbers_different_seed_different(tmp_path):
    spec = write_spec(tmp_path)
    a = run_spec(spec, tmp_path / "a", backend="serial", log=None)
    b = run_spec(spec, tmp_path / "b", backend="serial", log=None)
    assert results(a.dir) == results(b.dir) and len(results(a.dir)) == 4
    by_cell = {}
    for run in a.runs:
        by_cell.setdefault(run.cell["function"], []).append(json.loads((run.dir / "result.json").read_text()))
    for seed1, seed2 in by_cell.values():
        assert seed1["best_cost"] != seed2["best_cost"]
        assert seed1["best_x"] != seed2["best_x"]


FAILING = SPEC.replace('function = ["sphere", "rosenbrock"]', "fail_at = [-1, 3]")


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    spec = write_spec(tmp_path, FAILING)
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert res.counts == {"done": 2, "failed": 2, "running": 0, "partial": 0, "pending": 0}
    assert not res.ok
    bad = [r for r in res.runs if r.status == "failed"]
    assert {r.cell["fail_at"] for r in bad} == {3}
    err = json.loads((bad[0].dir / "error.json").read_text())
    assert err["type"] == "RuntimeError" and "fail_at=3 reached" in err["message"]
    assert "Traceback" in err["traceback"] and bad[0].error == f"RuntimeError: {err['message']}"
    sweep = json.loads((res.dir / "sweep.json").read_text())
    assert sorted(r["status"] for r in sweep["runs"]) == ["done", "done", "failed", "failed"]

    # skipped with retry_failed=False, retried (from the checkpoint) by default
    lines = []
    run_spec(spec, tmp_path / "out", backend="serial", retry_failed=False, log=lines.append)
    assert "0 to compute" in lines[0]
    again = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert again.counts["failed"] == 2 and again.counts["done"] == 2
    events = [e["event"] for e in read_events(bad[0].dir)]
    assert events == ["start", "failed", "resume", "failed"]
    assert (bad[0].dir / "error.prev.json").exists()


CRASHING = SPEC.replace('function = ["sphere", "rosenbrock"]', "crash_at = [-1, 2]").replace(
    "dim = 3", "dim = 3\nsleep = 0.03"
)


def test_a_crashing_worker_is_recorded_and_the_sweep_goes_on(tmp_path):
    # A worker that dies breaks the pool; the runs stopped with it are resubmitted.
    spec = write_spec(tmp_path, CRASHING)
    res = run_spec(spec, tmp_path / "out", backend="process", workers=2, log=None)
    for run in res.runs:
        if run.cell["crash_at"] == 2:
            assert run.status == "failed" and "WorkerDied" in run.error
            err = json.loads((run.dir / "error.json").read_text())
            assert err["recorded_by"] == "driver"
        else:
            assert run.status == "done"
            # Computed to completion exactly once. A run whose last generation was checkpointed
            # just before the crash took the pool down is resumed with nothing left to compute,
            # which appends no completion line (see toy.COMPLETIONS): that is no second run.
            events = [e["event"] for e in read_events(run.dir)]
            assert len(completions(run.dir)) == 1 or (not completions(run.dir) and "resume" in events)


def test_a_locked_run_is_left_alone(tmp_path):
    spec = write_spec(tmp_path)
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    victim = res.runs[0].dir
    (victim / "result.json").unlink()
    lock = RunLock(victim)
    assert lock.acquire() and is_locked(victim) and run_status(victim) == "running"
    assert not RunLock(victim).acquire()
    try:
        again = run_spec(spec, tmp_path / "out", backend="serial", log=None)
        assert again.counts["running"] == 1 and not (victim / "result.json").exists()
        record = json.loads((victim / "config.json").read_text())
        assert execute_run(record, str(tmp_path / "out" / "t"), False, "x")["status"] == "running"
    finally:
        lock.release()
    assert not is_locked(victim) and run_status(victim) == "partial"
    assert run_spec(spec, tmp_path / "out", backend="serial", log=None).ok


def test_a_config_clash_is_an_error(tmp_path):
    spec = write_spec(tmp_path)
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    run = res.runs[0].dir
    record = json.loads((run / "config.json").read_text())
    (run / "result.json").unlink()
    record["config"]["dim"] = 99
    out = execute_run(record, str(res.dir), False, "x")
    assert out["status"] == "failed" and "describes another run" in out["error"]


def test_unknown_backend(tmp_path):
    with pytest.raises(ValueError, match="unknown backend 'gpu'"):
        run_spec(write_spec(tmp_path), tmp_path / "out", backend="gpu", log=None)


def bad_return(config, run):
    return 3


def test_a_learner_returning_no_dict_fails(tmp_path, monkeypatch):
    from myomorph.experiments import learners

    monkeypatch.setitem(learners.LEARNERS, "bad-return", f"{__name__}:bad_return")
    spec = write_spec(tmp_path, 'name = "b"\nlearner = "bad-return"\nseeds = [1]\n')
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert res.runs[0].status == "failed" and "returned int, not a dict" in res.runs[0].error


def test_context_dir_is_the_run_dir(tmp_path):
    ctx = RunContext(tmp_path / "x" / "y", 3)
    assert ctx.run_dir.is_dir() and ctx.run_id == "y" and os.path.isdir(tmp_path / "x")
