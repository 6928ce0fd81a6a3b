"""Run-directory integrity (issue 12): damaged metrics, unwritable dirs, corrupt files."""

import csv
import json

import pytest

from myomorph.experiments import run_spec
from myomorph.experiments.store import read_events

SPEC = """
name = "damage"
learner = "toy-cmaes"
seeds = [1]
[base]
function = "sphere"
dim = 3
generations = 12
"""


def _rows(path):
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def _damage(path, how):
    data = path.read_bytes()
    lines = data.split(b"\n")
    if how == "truncate":  # the file cut after 8 of 12 rows
        path.write_bytes(b"\n".join(lines[:9]) + b"\n")
    elif how == "tear":  # cut in the middle of row 7
        path.write_bytes(b"\n".join(lines[:7]) + b"\n" + lines[7][: len(lines[7]) // 2])
    elif how == "hole":  # rows 5-8 lost in the middle
        path.write_bytes(b"\n".join(lines[:5] + lines[9:]))
    elif how == "delete":
        path.unlink()


@pytest.mark.parametrize("how", ["truncate", "tear", "hole", "delete"])
def test_damaged_metrics_of_an_interrupted_run_are_recomputed(tmp_path, how, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    first = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    run_dir = first.runs[0].dir
    good = _rows(run_dir / "metrics.csv")
    assert len(good) == 12
    (run_dir / "result.json").unlink()  # interrupted after its last checkpoint
    _damage(run_dir / "metrics.csv", how)
    capsys.readouterr()
    again = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert again.ok
    assert _rows(run_dir / "metrics.csv") == good  # all 12 rows, the same numbers
    events = [e for e in read_events(run_dir) if e["event"] == "metrics_damaged"]
    assert len(events) == 1 and events[0]["action"] == "recompute"
    assert events[0]["expected_rows"] == 12
    err = capsys.readouterr().err
    assert "metrics.csv" in err and "recomput" in err


def test_report_flags_runs_whose_metrics_are_not_contiguous(tmp_path):
    from myomorph.report import report
    from myomorph.report.load import load_sweep

    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace("seeds = [1]", "seeds = [1, 2]"))
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    bad, ok = res.runs[0].dir, res.runs[1].dir
    _damage(bad / "metrics.csv", "hole")
    sweep = load_sweep(res.dir)
    problems = {r.run_id: r.metrics_problem for r in sweep.runs}
    assert problems[ok.name] is None
    assert "generation" in problems[bad.name] and "missing" in problems[bad.name]
    page = report(res.dir).read_text()
    assert (
        "not contiguous" in page
        and bad.name in page
        and ok.name not in page.split("not contiguous")[1].split("\n\n")[0]
    )


TWO = """
name = "two"
learner = "toy-cmaes"
seeds = [1, 2]
[base]
function = "sphere"
dim = 2
generations = 3
"""


def _chattr(path, flag):
    import shutil
    import subprocess

    if shutil.which("chattr") is None:
        return False
    return subprocess.run(["chattr", flag, str(path)], capture_output=True).returncode == 0


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_an_unwritable_run_directory_does_not_abort_the_sweep(tmp_path, backend, capsys):
    from myomorph.experiments import load_spec

    spec = tmp_path / "spec.toml"
    spec.write_text(TWO)
    blocked_id = load_spec(spec).expand()[0].run_id
    blocked = tmp_path / "out" / "two" / blocked_id
    blocked.mkdir(parents=True)
    if not _chattr(blocked, "+i"):
        pytest.skip("chattr +i is not available here")
    try:
        res = run_spec(spec, tmp_path / "out", backend=backend, workers=2)
    finally:
        _chattr(blocked, "-i")
    status = {r.run_id: r.status for r in res.runs}
    assert status[blocked_id] == "failed" and list(status.values()).count("done") == 1
    err = capsys.readouterr().err
    assert blocked_id in err and "cannot be written" in err
    events = read_events(res.dir)  # the sweep's own events.jsonl
    assert [e["run_id"] for e in events if e["event"] == "run_unwritable"] == [blocked_id]
    sweep = json.loads((res.dir / "sweep.json").read_text())
    entry = next(r for r in sweep["runs"] if r["run_id"] == blocked_id)
    assert entry["status"] == "failed" and "cannot be written" in entry["error"]
    assert not list(blocked.iterdir())


def test_failing_writes_of_a_run_are_recorded_in_the_sweep_and_the_sweep_goes_on(tmp_path, monkeypatch, capsys):
    from myomorph.experiments import load_spec
    from myomorph.rundir import store as rstore

    spec = tmp_path / "spec.toml"
    spec.write_text(TWO)
    blocked_id = load_spec(spec).expand()[1].run_id
    real = rstore.atomic_write_bytes

    def full_disk(path, data):
        if blocked_id in str(path):
            raise OSError(28, "No space left on device", str(path))
        return real(path, data)

    monkeypatch.setattr(rstore, "atomic_write_bytes", full_disk)
    res = run_spec(spec, tmp_path / "out", backend="serial")
    status = {r.run_id: r.status for r in res.runs}
    assert status[blocked_id] == "failed" and list(status.values()).count("done") == 1
    assert "No space left" in capsys.readouterr().err
    assert [e["run_id"] for e in read_events(res.dir) if e["event"] == "run_unwritable"] == [blocked_id]


def test_a_failed_atomic_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    import os

    from myomorph.rundir import store as rstore

    (tmp_path / "x.json").write_text("old")

    def no_space(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", no_space)
    with pytest.raises(OSError, match="No space"):
        rstore.atomic_write_bytes(tmp_path / "x.json", b"new")
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]
    assert (tmp_path / "x.json").read_text() == "old"


def _one_run(tmp_path, text=SPEC):
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert res.ok
    return spec, res.runs[0].dir


def test_a_truncated_checkpoint_names_the_file_and_the_way_out(tmp_path):
    spec, run_dir = _one_run(tmp_path)
    good = (run_dir / "result.json").read_text()
    (run_dir / "result.json").unlink()  # interrupted
    ckpt = run_dir / "checkpoint.pkl"
    ckpt.write_bytes(ckpt.read_bytes()[:100])
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    error = res.runs[0].error
    assert res.runs[0].status == "failed"
    assert "checkpoint.pkl" in error and "truncated or corrupt" in error
    assert f"--restart-run {run_dir.name}" in error
    (run_dir / "mpc.ckpt.pkl").write_bytes(b"a phase checkpoint of the old attempt")
    again = run_spec(spec, tmp_path / "out", backend="serial", log=None, restart_runs=[run_dir.name])
    assert again.ok and (run_dir / "result.json").read_text() == good
    assert not (run_dir / "mpc.ckpt.pkl").exists()  # restarting discards the phase checkpoints too


def test_a_corrupt_result_does_not_count_as_done_and_is_recomputed(tmp_path):
    from myomorph.experiments.store import run_status

    spec, run_dir = _one_run(tmp_path)
    good = json.loads((run_dir / "result.json").read_text())
    (run_dir / "result.json").write_text('{"best_cost": 0.1')  # torn
    assert run_status(run_dir) != "done"
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert res.ok and json.loads((run_dir / "result.json").read_text()) == good
    assert "result_corrupt" in [e["event"] for e in read_events(run_dir)]


@pytest.mark.parametrize("name", ["config.json", "versions.json"])
def test_a_corrupt_run_record_names_the_file(tmp_path, name):
    spec, run_dir = _one_run(tmp_path)
    (run_dir / "result.json").unlink()
    (run_dir / name).write_text("{\x00")
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    if name == "versions.json":  # informational: rewritten, the run goes on
        assert res.ok and json.loads((run_dir / name).read_text())["python"]
        return
    assert res.runs[0].status == "failed"
    assert name in res.runs[0].error and "--restart-run" in res.runs[0].error
    assert run_spec(spec, tmp_path / "out", backend="serial", log=None, restart_runs=[run_dir.name]).ok


def test_a_corrupt_sweep_json_names_the_file_in_the_report(tmp_path):
    from myomorph.cli import main

    spec, run_dir = _one_run(tmp_path)
    (run_dir.parent / "sweep.json").write_text("[1, 2")
    with pytest.raises(ValueError, match="sweep.json.*corrupt"):
        from myomorph.report import report

        report(run_dir.parent)
    assert main(["report", str(run_dir.parent)]) == 2


def test_a_truncated_mpo_checkpoint_names_the_file(tmp_path):
    from myomorph.rl import MPOConfig, train

    tiny = dict(
        parallel=1,
        sequential=1,
        actor_sizes=[8],
        critic_sizes=[8],
        steps_before_batches=50,
        steps_between_batches=50,
        batch_iterations=1,
        batch_size=8,
        buffer_size=1000,
        num_samples=2,
        critic_num_samples=2,
    )
    train(
        "Pendulum-v1",
        MPOConfig.from_dict(tiny),
        steps=100,
        out_dir=tmp_path,
        test_episodes=0,
        epoch_steps=100,
        verbose=False,
    )
    ckpt = tmp_path / "checkpoint.pkl"
    ckpt.write_bytes(ckpt.read_bytes()[:-50])
    with pytest.raises(ValueError, match="checkpoint.pkl.*truncated or corrupt"):
        train(
            "Pendulum-v1",
            MPOConfig.from_dict(tiny),
            steps=200,
            out_dir=tmp_path,
            test_episodes=0,
            epoch_steps=100,
            verbose=False,
        )
