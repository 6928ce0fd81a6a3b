"""RunContext: seeded streams, metrics rows, checkpoints and their agreement on resume."""

import csv
import json

import numpy as np
import pytest

from myomorph.experiments import RunContext, get_learner
from myomorph.experiments.learners import learner_defaults


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_streams_depend_only_on_seed_and_name(tmp_path):
    a, b = RunContext(tmp_path, 7), RunContext(tmp_path, 7)
    assert np.array_equal(a.rng().random(5), b.rng().random(5))
    assert np.array_equal(a.rng("x").random(5), a.rng("x").random(5))  # fresh each call
    assert not np.array_equal(a.rng("x").random(5), a.rng("y").random(5))
    assert not np.array_equal(a.rng().random(5), RunContext(tmp_path, 8).rng().random(5))
    seeds = {RunContext(tmp_path, s).int_seed("cma") for s in range(200)}
    assert len(seeds) == 200 and min(seeds) >= 1 and max(seeds) < 2**31


def test_metrics_header_is_fixed_by_the_first_row(tmp_path):
    run = RunContext(tmp_path, 1)
    run.log_metrics({"step": 1, "cost": 0.1, "tag": "a"})
    run.log_metrics({"step": np.int64(2), "cost": np.float32(0.5)})
    with pytest.raises(ValueError, match=r"\['extra'\] are not in the header"):
        run.log_metrics({"step": 3, "extra": 1.0})
    with pytest.raises(TypeError, match="unsupported value"):
        run.log_metrics({"step": 3, "cost": [1, 2]})
    got = rows(tmp_path / "metrics.csv")
    assert got == [{"step": "1", "cost": "0.1", "tag": "a"}, {"step": "2", "cost": "0.5", "tag": ""}]
    third = 1 / 3
    run.log_metrics({"step": 3, "cost": third})
    assert float(rows(tmp_path / "metrics.csv")[-1]["cost"]) == third  # full precision


def test_resume_cuts_metrics_back_to_the_checkpoint(tmp_path):
    run = RunContext(tmp_path, 1)
    assert run.load_checkpoint() is None
    for i in range(3):
        run.log_metrics({"i": i})
    run.save_checkpoint({"i": 3})
    run.log_metrics({"i": 3})  # logged, then "killed" before the next checkpoint
    with open(tmp_path / "metrics.csv", "a") as f:
        f.write("4")  # a torn line
    again = RunContext(tmp_path, 1)
    assert again.load_checkpoint() == {"i": 3} and again.resumed
    assert [r["i"] for r in rows(tmp_path / "metrics.csv")] == ["0", "1", "2"]
    again.log_metrics({"i": 3})
    assert [r["i"] for r in rows(tmp_path / "metrics.csv")] == ["0", "1", "2", "3"]


def test_a_fresh_start_discards_old_metrics(tmp_path):
    run = RunContext(tmp_path, 1)
    run.log_metrics({"old": 1})
    fresh = RunContext(tmp_path, 1)  # no checkpoint: the learner starts over
    fresh.log_metrics({"new": 2})
    assert rows(tmp_path / "metrics.csv") == [{"new": "2"}]


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    run = RunContext(tmp_path, 1)
    run.save_checkpoint({"good": True})
    import pickle

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(pickle, "dumps", boom)
    with pytest.raises(OSError):
        run.save_checkpoint({"good": False})
    monkeypatch.undo()
    assert RunContext(tmp_path, 1).load_checkpoint() == {"good": True}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint.pkl"]


def test_progress_line(tmp_path, capsys):
    run = RunContext(tmp_path, 1, run_id="r1", progress_every=0.0)
    run.progress(0, 4)
    run.progress(2, 4, unit="gen")
    run.progress(4, 4, unit="gen")
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("[r1] 4/4 (100%)") and "gen/s ETA" in err[-1]
    once = RunContext(tmp_path, 1, run_id="r3", progress_every=0.0)
    once.progress(4, 4)  # the first call is the last (a resumed run's one remaining epoch)
    assert capsys.readouterr().err.strip() == "[r3] 4/4 (100%)"  # no rate it could not measure
    quiet = RunContext(tmp_path, 1, run_id="r2", progress_every=3600)
    quiet.progress(0, 4)
    quiet.progress(1, 4)
    assert capsys.readouterr().err == ""


def toy(tmp_path, seed=1, **config):
    conf = {**learner_defaults(get_learner("toy-cmaes")), "dim": 3, "generations": 12, **config}
    return get_learner("toy-cmaes")(conf, RunContext(tmp_path, seed))


def test_toy_cmaes_resume_equals_uninterrupted(tmp_path):
    straight = toy(tmp_path / "a")
    # the same run, stopped after 5 generations then continued from its checkpoint
    toy(tmp_path / "b", generations=5)
    np.random.seed(12345)  # whatever else used the global RNG meanwhile
    resumed = toy(tmp_path / "b")
    assert json.dumps(resumed) == json.dumps(straight)
    a, b = rows(tmp_path / "a" / "metrics.csv"), rows(tmp_path / "b" / "metrics.csv")
    for r in a + b:
        del r["wall_s"]
    assert a == b and len(a) == 12


def test_toy_cmaes_seeds(tmp_path):
    one, again, two = toy(tmp_path / "1"), toy(tmp_path / "1b"), toy(tmp_path / "2", seed=2)
    assert one == again
    assert one["best_cost"] != two["best_cost"] and one["best_x"] != two["best_x"]
    assert not (tmp_path / "outcmaes").exists()
