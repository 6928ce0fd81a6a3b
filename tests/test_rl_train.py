"""End-to-end trainer tests: smoke run, exact resume, seeding, play, runner entry point."""

import csv
import json
import math
import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from myomorph.rl import MPOConfig, evaluate, load_policy, run_training, train
from myomorph.rundir.context import read_checkpoint
from myomorph.rl.logger import COLUMNS, TIMING_COLUMNS, read_log

torch.set_num_threads(1)

TINY = dict(
    parallel=1,
    sequential=2,
    actor_sizes=[32, 32],
    critic_sizes=[32, 32],
    steps_before_batches=100,
    steps_between_batches=20,
    batch_iterations=4,
    batch_size=32,
    buffer_size=10_000,
    num_samples=8,
    critic_num_samples=8,
)
ENV = "Pendulum-v1"
SHORT = {"max_episode_steps": 60}  # short episodes: several end inside each epoch


def _train(out, steps, seed=0, **changes):
    return train(
        ENV,
        MPOConfig.from_dict({**TINY, **changes}),
        steps=steps,
        seed=seed,
        out_dir=out,
        env_kwargs=SHORT,
        test_episodes=1,
        epoch_steps=100,
        verbose=False,
    )


def _reproducible(rows):
    return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in rows]


def _weights(run_dir):
    return read_checkpoint(run_dir / "checkpoint.pkl")["state"]["agent"]


def _assert_same_state(a, b):
    for key in ("model",):
        for name in a[key]:
            assert torch.equal(a[key][name], b[key][name]), name
    for name in ("obs", "actions", "next_obs", "rewards", "discounts"):
        assert torch.equal(a["replay"][name], b["replay"][name]), name
    assert a["replay"]["rng"] == b["replay"]["rng"]
    assert torch.equal(a["explore_gen"], b["explore_gen"])
    assert torch.equal(a["update_gen"], b["update_gen"])
    assert torch.equal(a["updater"]["log_duals"], b["updater"]["log_duals"])


def test_smoke_run_writes_log_checkpoint_and_finite_losses(tmp_path, capsys):
    start = time.perf_counter()
    result = train(
        ENV,
        MPOConfig.from_dict(TINY),
        steps=300,
        seed=0,
        out_dir=tmp_path,
        env_kwargs=SHORT,
        test_episodes=2,
        epoch_steps=100,
    )
    elapsed = time.perf_counter() - start
    out = capsys.readouterr().out
    assert "steps/s" in out and "ETA" in out and "epoch 3" in out
    rows = read_log(tmp_path / "metrics.csv")
    assert len(rows) == 3 and list(rows[0]) == list(COLUMNS)
    assert [int(r["step"]) for r in rows] == [100, 200, 300]
    last = rows[-1]
    for key in ("critic_loss", "policy_loss", "temperature", "test_return_mean"):
        assert math.isfinite(float(last[key])), key
    assert int(last["updates"]) > 0 and float(last["steps_per_second"]) > 0
    assert (tmp_path / "checkpoint.pkl").exists() and (tmp_path / "config.json").exists()
    assert json.loads((tmp_path / "result.json").read_text()) == result
    assert result["steps"] == 300 and result["env_state"] == "pickle"
    times = [float(r["time"]) for r in rows]
    assert times == sorted(times) and 0 < result["wall_time"] <= elapsed
    assert not list(tmp_path.glob(".*.tmp*"))  # atomic writes left no temp files
    # the same run directory as any runner run: report reads it, no mpo/ folder
    assert {"config.json", "versions.json", "events.jsonl", "metrics.csv", "checkpoint.pkl", "result.json", "lock"} <= {
        p.name for p in tmp_path.iterdir()
    }
    assert not (tmp_path / "mpo").exists()


@pytest.mark.parametrize(
    "changes",
    [
        {"env_state": "pickle"},
        {"env_state": "reseed"},
        {"env_state": "pickle", "parallel": 2, "sequential": 1, "return_normalizer": True},
    ],
    ids=["pickle", "reseed", "async-2proc"],
)
def test_resume_is_bit_identical(tmp_path, changes):
    straight, split = tmp_path / "straight", tmp_path / "split"
    _train(straight, 400, **changes)
    _train(split, 200, **changes)
    # An epoch that finished after the last checkpoint is dropped on resume:
    with open(split / "metrics.csv", "a") as handle:
        handle.write(",".join(["999"] * len(COLUMNS)) + "\n")
    _train(split, 400, **changes)
    rows_a, rows_b = read_log(straight / "metrics.csv"), read_log(split / "metrics.csv")
    assert len(rows_a) == 4
    assert _reproducible(rows_a) == _reproducible(rows_b)
    _assert_same_state(_weights(straight), _weights(split))


def test_same_seed_same_numbers_other_seed_other_numbers(tmp_path, capfd):
    _train(tmp_path / "a", 200, seed=3)
    captured = capfd.readouterr()
    assert captured.out == "" and "ETA" not in captured.err  # verbose=False into out_dir: quiet
    _train(tmp_path / "b", 200, seed=3)
    _train(tmp_path / "c", 200, seed=4)
    rows = {k: _reproducible(read_log(tmp_path / k / "metrics.csv")) for k in "abc"}
    assert rows["a"] == rows["b"] and rows["a"] != rows["c"]
    _assert_same_state(_weights(tmp_path / "a"), _weights(tmp_path / "b"))
    a, c = _weights(tmp_path / "a"), _weights(tmp_path / "c")
    assert not torch.equal(a["model"]["actor.loc.weight"], c["model"]["actor.loc.weight"])


class _Unpicklable:
    """A Pendulum factory whose envs hold a lock (cannot be pickled)."""

    def __call__(self, **kwargs):
        import gymnasium as gym

        env = gym.make(ENV, **kwargs)
        env.unwrapped.lock = threading.Lock()
        return env


def test_auto_env_state_falls_back_to_reseed_and_still_resumes_exactly(tmp_path):
    def run(out, steps):
        return train(
            _Unpicklable(),
            MPOConfig.from_dict(TINY),
            steps=steps,
            seed=0,
            out_dir=out,
            env_kwargs=SHORT,
            test_episodes=1,
            epoch_steps=100,
            verbose=False,
        )

    assert run(tmp_path / "a", 300)["env_state"] == "reseed"
    run(tmp_path / "b", 100)
    run(tmp_path / "b", 300)
    assert _reproducible(read_log(tmp_path / "a" / "metrics.csv")) == _reproducible(
        read_log(tmp_path / "b" / "metrics.csv")
    )


def test_resume_refuses_other_settings(tmp_path):
    _train(tmp_path, 100)
    with pytest.raises(ValueError, match="other settings"):
        _train(tmp_path, 200, lr_actor=1e-3)


def test_load_policy_and_evaluate(tmp_path):
    _train(tmp_path, 200)
    policy = load_policy(tmp_path)
    action = policy(np.zeros(3, np.float32))
    assert action.shape == (1,) and -2.0 <= action[0] <= 2.0
    a = evaluate(tmp_path, episodes=2, seed=5, env_kwargs=SHORT)
    b = evaluate(tmp_path, episodes=2, seed=5, env_kwargs=SHORT)
    assert a["score"] == b["score"] and len(a["returns"]) == 2 and a["lengths"] == [60, 60]
    with pytest.warns(UserWarning, match="no video"):
        c = evaluate(tmp_path, episodes=1, seed=5, env_kwargs=SHORT, video_dir=tmp_path / "video")
    assert c["video"] is None or (tmp_path / "video").exists()


def test_run_training_dict_entry_point(tmp_path):
    spec = dict(env_id=ENV, env_kwargs=SHORT, steps=200, epoch_steps=100, test_episodes=1, agent=TINY)
    first = run_training(dict(spec, steps=100), tmp_path, seed=1)
    assert first["steps"] == 100
    second = run_training(spec, tmp_path, seed=1)  # resumes to 200
    assert second["steps"] == 200 and second["epochs"] == 2
    assert math.isfinite(second["test_return_mean"]) and second["wall_time"] > 0
    assert run_training(spec, tmp_path, seed=1) == second  # finished: reported, not re-run
    with open(tmp_path / "metrics.csv") as handle:
        assert len(list(csv.DictReader(handle))) == 2
    with pytest.raises(KeyError, match="stepz"):
        run_training(dict(spec, stepz=3), tmp_path, seed=1)
    with pytest.raises(KeyError, match="lr_x"):
        run_training(dict(spec, agent={"lr_x": 1}), tmp_path, seed=1)


def test_rl_streams_are_the_seed_sequences_they_always_were():
    # The streams of the old rl seeding module, written out: SeedSequence(seed, spawn_key=key)
    from myomorph.rl.trainer import AGENT, TEST_ENVS, TRAIN_ENVS, int_seeds
    from myomorph.rundir import RunContext, seed_sequence

    assert seed_sequence(7, AGENT).spawn_key == (0,)
    for key in [(TRAIN_ENVS, 0), (TRAIN_ENVS, 5), (TEST_ENVS, 3)]:
        expected = np.random.SeedSequence(entropy=7, spawn_key=key).generate_state(4)
        assert int_seeds(7, 4, key) == [int(v) for v in expected]
    run = RunContext.__new__(RunContext)
    run.seed = 7
    assert run.seed_sequence((TRAIN_ENVS, 2)).spawn_key == (1, 2)
    # named streams keep their old keys (sha256 of the name), tuple entries each get one
    named = run.seed_sequence("env").spawn_key
    assert run.seed_sequence(("env", 3)).spawn_key == (*named, 3)


def test_train_extends_a_finished_run_when_steps_grow(tmp_path):
    first = _train(tmp_path, 100)
    assert first["steps"] == 100
    second = _train(tmp_path, 200)
    assert second["steps"] == 200 and len(read_log(tmp_path / "metrics.csv")) == 2
    events = [json.loads(line)["event"] for line in (tmp_path / "events.jsonl").open()]
    assert events == ["start", "done", "extended", "resume", "done"]
    assert json.loads((tmp_path / "result.prev.json").read_text()) == first


def test_a_finished_run_without_its_replay_still_reports_and_is_evaluated_but_not_extended(tmp_path):
    from myomorph.rl.trainer import drop_replay

    first = _train(tmp_path, 100)
    policy = load_policy(tmp_path)
    obs = np.zeros(3)
    before = policy(obs)
    size = (tmp_path / "checkpoint.pkl").stat().st_size
    saved = drop_replay(tmp_path)
    assert saved > 0 and (tmp_path / "checkpoint.pkl").stat().st_size == size - saved
    assert "replay" not in read_checkpoint(tmp_path / "checkpoint.pkl")["state"]["agent"]
    assert drop_replay(tmp_path) == 0  # already slim
    assert _train(tmp_path, 100) == first  # resumes the finished training: the same report
    np.testing.assert_array_equal(load_policy(tmp_path)(obs), before)
    with pytest.raises(ValueError, match="without the replay buffer"):
        _train(tmp_path, 200)
    assert _train(tmp_path, 100) == first  # the refusal left the run finished


def test_a_checkpoint_from_before_a_new_config_field_still_resumes(tmp_path):
    import pickle

    first = _train(tmp_path, 100)
    path = tmp_path / "checkpoint.pkl"
    payload = read_checkpoint(path)
    del payload["state"]["settings"]["agent"]["target_precision"]  # written before the field existed
    path.write_bytes(pickle.dumps(payload))
    (tmp_path / "result.json").unlink()  # so that the run resumes from the checkpoint
    assert _train(tmp_path, 100) == first
    payload["state"]["settings"]["agent"]["lr_actor"] = 1.0  # a real difference is still one
    path.write_bytes(pickle.dumps(payload))
    (tmp_path / "result.json").unlink()
    with pytest.raises(ValueError, match="other settings"):
        _train(tmp_path, 100)


def test_drop_replay_refuses_an_unfinished_run(tmp_path):
    from myomorph.rl.trainer import drop_replay

    _train(tmp_path, 100)
    (tmp_path / "result.json").unlink()
    with pytest.raises(ValueError, match="not finished"):
        drop_replay(tmp_path)


def test_myomorph_train_makes_a_run_directory_report_and_play_read(tmp_path):
    import subprocess
    import sys

    config = tmp_path / "agent.toml"
    config.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in TINY.items()) + "\n")
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
    cmd = [sys.executable, "-m", "myomorph.cli"]
    done = subprocess.run(
        cmd
        + [
            "train",
            ENV,
            "--config",
            str(config),
            "--steps",
            "200",
            "--epoch-steps",
            "100",
            "--test-episodes",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    rows = read_log(out / "metrics.csv")
    assert [r["step"] for r in rows] == ["100", "200"]
    record = json.loads((out / "config.json").read_text())
    assert record["learner"] == "mpo" and record["seed"] == 0 and record["config"]["steps"] == 200
    rep = subprocess.run(cmd + ["report", str(out)], capture_output=True, text=True, env=env, timeout=300)
    assert rep.returncode == 0, rep.stderr
    page = (out / "report" / "report.md").read_text()
    assert "1 done" in page and "`test_return_mean` against `step`" in page
    play = subprocess.run(
        cmd + ["play", str(out), "--episodes", "1"], capture_output=True, text=True, env=env, timeout=300
    )
    assert play.returncode == 0 and play.stdout.startswith("score"), play.stderr


def test_rl_does_not_import_the_runner():
    import ast

    import myomorph.rl

    for path in Path(myomorph.rl.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            assert not any(n.startswith("myomorph.experiments") for n in names), path


class _Exploit:
    """Unpickling this runs code (it touches a marker file)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_policy_file_is_weights_only_and_gives_the_checkpoints_actions(tmp_path):
    import pickle

    from myomorph.rl.agent import MPOAgent
    from myomorph.rl.policy_file import PolicyFileError

    _train(tmp_path, 200)
    ckpt = read_checkpoint(tmp_path / "checkpoint.pkl")["state"]
    agent = MPOAgent(3, 1, MPOConfig.from_dict({**TINY, "buffer_size": 1, "parallel": 1, "sequential": 1}), num_envs=1)
    agent.load_state_dict({k: v for k, v in ckpt["agent"].items() if k != "replay"})
    obs = np.random.default_rng(0).normal(size=(16, 3)).astype(np.float32)
    (tmp_path / "checkpoint.pkl").unlink()  # load_policy reads policy.pt only
    policy = load_policy(tmp_path)
    np.testing.assert_array_equal(policy.agent.test_act(obs), agent.test_act(obs))
    torch.load(tmp_path / "policy.pt", weights_only=True)  # loads without unpickling code
    # a crafted file in its place is refused, its code never runs
    marker = tmp_path / "pwned"
    for write in (
        lambda p: p.write_bytes(pickle.dumps(_Exploit(marker))),
        lambda p: torch.save({"format": "myomorph-policy-1", "x": _Exploit(marker)}, p),
    ):
        write(tmp_path / "policy.pt")
        with pytest.raises(PolicyFileError, match="refused"):
            load_policy(tmp_path)
        assert not marker.exists()
    pickle.loads(pickle.dumps(_Exploit(marker)))  # (the exploit does work when unpickled)
    assert marker.exists()


def test_sigkilled_myomorph_train_resumes_to_the_uninterrupted_run(tmp_path):
    import signal
    import subprocess
    import sys

    config = tmp_path / "agent.toml"
    config.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in TINY.items()) + "\ntorch_threads = 1\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}

    def command(out):
        return [
            sys.executable,
            "-m",
            "myomorph.cli",
            "train",
            ENV,
            "--config",
            str(config),
            "--steps",
            "600",
            "--epoch-steps",
            "100",
            "--test-episodes",
            "1",
            "--env-kwargs",
            json.dumps(SHORT),
            "--out",
            str(out),
        ]

    straight, killed = tmp_path / "straight", tmp_path / "killed"
    assert subprocess.run(command(straight), env=env, capture_output=True, timeout=300).returncode == 0
    for _ in range(2):  # killed twice, at different points of the run
        proc = subprocess.Popen(command(killed), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        log = killed / "metrics.csv"
        start_rows = len(read_log(log)) if log.exists() else 0
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if log.exists() and len(read_log(log)) >= start_rows + 2:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert not (killed / "result.json").exists()
    assert subprocess.run(command(killed), env=env, capture_output=True, timeout=300).returncode == 0
    rows_a, rows_b = read_log(straight / "metrics.csv"), read_log(killed / "metrics.csv")
    assert len(rows_a) == 6 and _reproducible(rows_a) == _reproducible(rows_b)
    _assert_same_state(_weights(straight), _weights(killed))
    events = [e["event"] for e in map(json.loads, (killed / "events.jsonl").open())]
    assert events.count("resume") >= 1 and events[-1] == "done"


def test_reaching_logs_the_final_hand_goal_distance(tmp_path):
    from myomorph.rl.trainer import run_test_episodes

    result = train(
        "myomorph/ArmReachPrecise-torque-v0",
        MPOConfig.from_dict({**TINY, "steps_before_batches": 50}),
        steps=100,
        seed=0,
        out_dir=tmp_path,
        test_episodes=2,
        epoch_steps=100,
        verbose=False,
    )
    (row,) = read_log(tmp_path / "metrics.csv")
    logged = float(row["test_final_distance_mean"])
    assert result["test_final_distance_mean"] == logged
    # the same number as the hand site's distance to the goal body after replaying the episodes
    import gymnasium as gym

    from myomorph.rl.trainer import TEST_ENVS, int_seeds

    env = gym.make("myomorph/ArmReachPrecise-torque-v0")
    _, _, distances = run_test_episodes(load_policy(tmp_path).agent, env, int_seeds(0, 2, (TEST_ENVS, 0)))
    data = env.unwrapped.data
    last = np.linalg.norm(data.site("hand").xpos - data.body("goal").xpos)
    assert len(distances) == 2 and math.isclose(distances[-1], last, rel_tol=1e-9)
    assert math.isclose(np.mean(distances), logged, rel_tol=1e-12) and 0.0 < logged < 2.0
    # Pendulum reports no distance: the column stays empty
    assert _train(tmp_path / "pendulum", 100)["test_final_distance_mean"] is None


def test_a_log_without_a_newer_column_still_resumes(tmp_path, monkeypatch):
    from myomorph.rundir import RunContext

    log_metrics = RunContext.log_metrics

    def older_log(self, row):  # a run started before the column existed
        log_metrics(self, {k: v for k, v in row.items() if k != "test_final_distance_mean"})

    monkeypatch.setattr(RunContext, "log_metrics", older_log)
    _train(tmp_path, 100)
    monkeypatch.setattr(RunContext, "log_metrics", log_metrics)
    _train(tmp_path, 200)
    resumed = read_log(tmp_path / "metrics.csv")
    assert len(resumed) == 2 and "test_final_distance_mean" not in resumed[1]
    assert list(resumed[1]) == [c for c in COLUMNS if c != "test_final_distance_mean"]


def _policy_tensors(path):
    from myomorph.rl.policy_file import read_policy_file

    header, model, _ = read_policy_file(path)
    return header, model


def test_the_best_epochs_policy_is_kept_and_resumes_exactly(tmp_path):
    """policy_best.pt is the policy of the epoch with the highest mean test return (the first of
    a tie), named in its header; a resumed run keeps the same one."""
    straight, split = tmp_path / "straight", tmp_path / "split"
    _train(straight, 500)
    rows = read_log(straight / "metrics.csv")
    returns = [float(row["test_return_mean"]) for row in rows]
    best = int(np.argmax(returns))
    header, model = _policy_tensors(straight / "policy_best.pt")
    assert header["trained"] == {
        "since_epoch": 1,
        "epoch": best + 1,
        "step": int(rows[best]["step"]),
        "test_return_mean": returns[best],
    }
    policy = load_policy(straight, "best")
    assert policy.trained == header["trained"] and load_policy(straight).trained is None
    _train(split, 200)
    _train(split, 500)
    header_b, model_b = _policy_tensors(split / "policy_best.pt")
    assert header_b["trained"] == header["trained"]
    assert all(torch.equal(model[k], model_b[k]) for k in model)
    if best + 1 < len(rows):  # the best epoch is not the last: the files differ
        _, last = _policy_tensors(straight / "policy.pt")
        assert not all(torch.equal(model[k], last[k]) for k in model)
    with pytest.raises(ValueError, match="which"):
        load_policy(straight, "median")


def test_a_checkpoint_from_before_the_best_policy_tracks_it_from_its_resume(tmp_path):
    import pickle

    _train(tmp_path, 200)
    path = tmp_path / "checkpoint.pkl"
    payload = read_checkpoint(path)
    del payload["state"]["counters"]["best"]  # written before the trainer kept the best policy
    path.write_bytes(pickle.dumps(payload))
    (tmp_path / "policy_best.pt").unlink()
    _train(tmp_path, 400)
    header, _ = _policy_tensors(tmp_path / "policy_best.pt")
    assert header["trained"]["since_epoch"] == 3 and header["trained"]["epoch"] >= 3


def test_evaluate_counts_the_greedy_actions_at_a_bound(tmp_path, monkeypatch):
    import gymnasium as gym

    from myomorph.rl import play

    saturated = play._BoundTally(
        type("Agent", (), {"test_act": lambda self, obs: np.array([[1.0, -0.995, 0.3, 0.0]])})()
    )
    for _ in range(3):
        saturated.test_act(None)
    assert (saturated.at_bound, saturated.components) == (6, 12)

    _train(tmp_path, 200)
    # the tiny policy is nowhere near its bounds: a low threshold makes the count a partial one
    monkeypatch.setattr(play, "AT_BOUND", 0.3)
    out = evaluate(tmp_path, episodes=2, seed=5, env_kwargs=SHORT)
    # recounted by replaying the same seeded episodes with the policy's own unit actions
    policy, env = load_policy(tmp_path), gym.make(ENV, **SHORT)
    at, total = 0, 0
    for episode_seed in play.int_seeds(5, 2, play.EVALUATION_STREAM):
        obs, _ = env.reset(seed=episode_seed)
        done = False
        while not done:
            unit = policy.unit_action(obs)
            at, total = at + int(np.sum(np.abs(unit) >= play.AT_BOUND)), total + unit.size
            obs, _, terminated, truncated, _ = env.step(policy(obs))
            done = terminated or truncated
    assert 0 < at < total == sum(out["lengths"]) and out["at_bound"] == at / total
