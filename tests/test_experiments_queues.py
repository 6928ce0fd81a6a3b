"""``myomorph reproduce --queues N``: N runner processes over one root compute every run once."""

import json
import sys

import pytest

from myomorph.experiments import reproduce as reproduce_mod
from myomorph.experiments.queues import QueueError, queue_command, run_queues
from myomorph.experiments.store import read_events

SPEC = """
name = "toyq"
learner = "toy-cmaes"
seeds = [1, 2, 3]
[base]
dim = 2
generations = 4
popsize = 4
sleep = {sleep}
[grid]
function = ["sphere", "rosenbrock"]
"""


def _spec(tmp_path, sleep=0.3):
    path = tmp_path / "toyq.toml"
    path.write_text(SPEC.format(sleep=sleep))
    return path


def test_two_queues_compute_every_run_once_then_one_page(tmp_path):
    spec = _spec(tmp_path)
    lines = []
    page = reproduce_mod.reproduce(tmp_path / "out", "paper", specs=[str(spec)], claims=(), queues=2, log=lines.append)
    sweep = tmp_path / "out" / "toyq"
    runs = sorted(p for p in sweep.iterdir() if (p / "config.json").exists())
    assert len(runs) == 6
    for run in runs:
        events = [e["event"] for e in read_events(run)]
        assert events.count("start") == 1 and events[-1] == "done", (run.name, events)
        assert json.loads((run / "result.json").read_text())["generations"] == 4
    # both queues computed runs, and each run's [k/n] line came from one of them
    done = [line for line in lines if ": done " in line]
    assert len(done) == 6 and {line.split("]")[0] for line in done} == {"[queue 1", "[queue 2"}
    assert page == tmp_path / "out" / "reproduce-paper.md" and "toyq" in page.read_text()
    # run again: nothing left, nothing computed
    lines.clear()
    reproduce_mod.reproduce(tmp_path / "out", "paper", specs=[str(spec)], claims=(), queues=2, log=lines.append)
    assert not [line for line in lines if ": done " in line]


def test_a_failed_queue_is_reported_after_the_others_end(tmp_path, monkeypatch):
    from myomorph.experiments import queues

    code = "import sys, time; print('boom'); time.sleep(0.2); sys.exit(3)"
    monkeypatch.setattr(queues, "queue_command", lambda *a, **k: [sys.executable, "-c", code])
    lines = []
    with pytest.raises(QueueError, match="^queue 1 exited with status 3, queue 2 exited with status 3$"):
        run_queues(tmp_path, "quick", ["toy"], 2, log=lines.append)
    assert sorted(lines) == ["[queue 1] boom", "[queue 2] boom"]


def test_a_bad_spec_is_an_error_before_any_queue_starts(tmp_path):
    from myomorph.experiments.spec import SpecError

    with pytest.raises(SpecError, match="missing.toml"):
        reproduce_mod.reproduce(tmp_path / "out", "paper", specs=[str(tmp_path / "missing.toml")], claims=(), queues=2)
    assert not (tmp_path / "out" / "reproduce-paper.md").exists()


def test_queue_arguments(tmp_path):
    cmd = queue_command(tmp_path, "medium", ["a", "b"], reuse=False)
    assert cmd[:3] == [sys.executable, "-m", "myomorph.experiments"]
    assert cmd[cmd.index("--workers") + 1] == "1" and "--compute-only" in cmd and cmd[-1] == "--no-reuse"
    with pytest.raises(ValueError, match="at least 2"):
        run_queues(tmp_path, "quick", ["toy"], 1, log=print)
    with pytest.raises(ValueError, match="backend 'process'"):
        reproduce_mod.reproduce(tmp_path, "quick", specs=["toy"], claims=(), queues=2, backend="serial")
    with pytest.raises(ValueError, match="positive"):
        reproduce_mod.reproduce(tmp_path, "quick", specs=["toy"], claims=(), queues=0)


def test_sigterm_stops_every_queue(tmp_path, monkeypatch):
    import os
    import signal
    import threading
    import time

    from myomorph.experiments import queues

    code = "import time; print('started', flush=True); time.sleep(60)"
    monkeypatch.setattr(queues, "queue_command", lambda *a, **k: [sys.executable, "-c", code])
    lines = []
    timer = threading.Timer(1.5, os.kill, (os.getpid(), signal.SIGTERM))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        run_queues(tmp_path, "quick", ["toy"], 2, log=lines.append)
    assert time.monotonic() - start < 30  # the queues were stopped, not waited for
    assert signal.getsignal(signal.SIGTERM) is not queues._interrupt  # the handler is put back


def test_queues_started_in_the_background_stop_on_sigint_at_once(tmp_path):
    """``myomorph reproduce --queues 2 ... &`` from a script: the shell starts it with SIGINT
    ignored and every queue inherits that; the queues must still stop on their SIGINT (not be
    killed a minute later, with their runs never recording the interruption)."""
    import signal
    import subprocess
    import time

    spec = _spec(tmp_path, sleep=2.0)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "myomorph.experiments", "reproduce", "--budget", "paper", "--out", str(out)]
    cmd += ["--queues", "2", "--specs", str(spec)]
    ignore = lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)  # noqa: E731 - what `cmd &` does
    proc = subprocess.Popen(cmd, preexec_fn=ignore, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sweep = out / "toyq"
    deadline = time.monotonic() + 60
    while not list(sweep.glob("*/events.jsonl")) and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(1.0)  # the queues are inside their runs
    stopped = time.monotonic()
    proc.send_signal(signal.SIGINT)
    output = proc.communicate(timeout=50)[0]
    assert time.monotonic() - stopped < 20, output  # not the 60 s kill
    assert proc.returncode == 130, output
    kinds = [e["event"] for run in sweep.iterdir() if (run / "events.jsonl").exists() for e in read_events(run)]
    assert "interrupted" in kinds, (kinds, output)
