"""Kill a sweep with SIGKILL at random moments, rerun it: the results equal an uninterrupted
sweep's, and no run is computed twice."""

import csv
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import myomorph
from myomorph.experiments import run_spec
from myomorph.experiments.store import read_events

SRC = str(Path(myomorph.__file__).resolve().parents[1])
GENERATIONS = 30
SPEC = f"""
name = "kill"
learner = "toy-cmaes"
seeds = [1, 2, 3]
[base]
dim = 4
generations = {GENERATIONS}
sleep = 0.01
[grid]
function = ["sphere", "rosenbrock"]
"""


def start_sweep(spec, out, *extra):
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [
        sys.executable,
        "-m",
        "myomorph.experiments",
        "run",
        str(spec),
        "--out",
        str(out),
        *(extra or ("--workers", "2")),
    ]
    return subprocess.Popen(cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def children(pid):
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except FileNotFoundError:
        return []


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def wait_for_progress(sweep_dir, proc, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if any(p.stat().st_size > 0 for p in sweep_dir.glob("*/metrics.csv")):
            return
        time.sleep(0.01)
    raise AssertionError("the sweep made no progress")


def metric_rows(run_dir):
    with open(run_dir / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        del row["wall_s"]  # the only column that depends on timing
    return rows


def test_sigkill_at_random_moments_then_resume(tmp_path):
    spec = tmp_path / "kill.toml"
    spec.write_text(SPEC)
    rng = random.Random()
    seed = rng.randrange(2**32)
    rng.seed(seed)
    print(f"kill-time seed {seed}")
    sweep_dir = tmp_path / "killed" / "kill"
    interrupted_runs = set()
    for attempt in range(2):
        proc = start_sweep(spec, tmp_path / "killed")
        wait_for_progress(sweep_dir, proc)
        time.sleep(rng.uniform(0.0, 0.5))
        workers = children(proc.pid)
        if attempt == 0:
            os.killpg(proc.pid, signal.SIGKILL)  # the whole machine "crashes"
        else:
            os.kill(proc.pid, signal.SIGKILL)  # only the driver dies: workers must follow
        proc.wait()
        deadline = time.monotonic() + 10
        while any(alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(alive(w) for w in workers), "orphaned workers kept running"
        interrupted_runs |= {
            p.parent.name for p in sweep_dir.glob("*/checkpoint.pkl") if not (p.parent / "result.json").exists()
        }
    assert interrupted_runs, "no kill landed while a run was in progress"

    final = run_spec(spec, tmp_path / "killed", workers=2, log=None)
    reference = run_spec(spec, tmp_path / "straight", workers=2, log=None)
    assert final.ok and reference.ok and len(final.runs) == 6

    resumed = 0
    for run, ref in zip(final.runs, reference.runs):
        assert run.run_id == ref.run_id
        # bit-identical results and metrics rows, each generation logged exactly once
        assert (run.dir / "result.json").read_text() == (ref.dir / "result.json").read_text()
        rows = metric_rows(run.dir)
        assert rows == metric_rows(ref.dir)
        assert [int(r["generation"]) for r in rows] == list(range(1, GENERATIONS + 1))
        # the learner computed the last generation at most once; nothing restarted after done
        assert len((run.dir / "completions.log").read_text().splitlines()) <= 1
        assert len((ref.dir / "completions.log").read_text().splitlines()) == 1
        events = [e["event"] for e in read_events(run.dir)]
        assert events.count("done") == 1 and events[-1] == "done"
        resumed += "resume" in events
    assert resumed >= 1


def test_two_runners_never_compute_the_same_run(tmp_path):
    spec = tmp_path / "kill.toml"
    spec.write_text(SPEC.replace(f"generations = {GENERATIONS}", "generations = 15"))
    procs = [start_sweep(spec, tmp_path / "out", "--backend", "serial") for _ in range(2)]
    assert [p.wait(timeout=120) for p in procs] in ([0, 0], [0, 1], [1, 0])
    final = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert final.ok
    for run in final.runs:
        assert len((run.dir / "completions.log").read_text().splitlines()) == 1
        assert [e["event"] for e in read_events(run.dir)] == ["start", "done"]
