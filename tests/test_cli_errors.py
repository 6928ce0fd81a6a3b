"""CLI user mistakes: one line, exit 2, nothing half-made; train locks its directory."""

import pytest

from myomorph.cli import main

TINY_TOML = """parallel = 1
sequential = 1
actor_sizes = [8]
critic_sizes = [8]
steps_before_batches = 50
steps_between_batches = 50
batch_iterations = 1
batch_size = 8
buffer_size = 1000
num_samples = 2
critic_num_samples = 2
"""


def _train_args(tmp_path, *extra, out=None, env="Pendulum-v1"):
    config = tmp_path / "tiny.toml"
    if not config.exists():
        config.write_text(TINY_TOML)
    return [
        "train",
        env,
        "--config",
        str(config),
        "--steps",
        "100",
        "--epoch-steps",
        "100",
        "--test-episodes",
        "0",
        "--out",
        str(out or tmp_path / "run"),
        *extra,
    ]


def _one_line_exit_2(capsys, argv, *words):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


def test_unknown_env_id(tmp_path, capsys):
    _one_line_exit_2(
        capsys, _train_args(tmp_path, env="myomorph/ArmReachPrecize-muscle-v0"), "ArmReachPrecize", "myomorph envs"
    )
    assert not (tmp_path / "run").exists()


def test_unknown_key_in_config(tmp_path, capsys):
    (tmp_path / "tiny.toml").write_text(TINY_TOML + "lr_actorr = 0.1\n")
    _one_line_exit_2(capsys, _train_args(tmp_path), "lr_actorr", "tiny.toml")
    assert not (tmp_path / "run").exists()


def test_bad_env_kwargs(tmp_path, capsys):
    _one_line_exit_2(capsys, _train_args(tmp_path, "--env-kwargs", '{"gravity": '), "--env-kwargs")
    _one_line_exit_2(capsys, _train_args(tmp_path, "--env-kwargs", '{"nope": 1}'), "nope")
    assert not (tmp_path / "run").exists()


def test_out_at_a_file_or_under_one(tmp_path, capsys):
    target = tmp_path / "afile"
    target.write_text("x")
    _one_line_exit_2(capsys, _train_args(tmp_path, out=target), "--out", "afile")
    _one_line_exit_2(capsys, _train_args(tmp_path, out=target / "run"), "--out")
    assert target.read_text() == "x"


def test_negative_workers(tmp_path, capsys):
    _one_line_exit_2(capsys, ["run", "toy", "--quick", "--workers", "-3", "--out", str(tmp_path)], "--workers", "-3")


def test_train_locks_its_directory(tmp_path, capsys):
    from myomorph.rundir import RunLocked, store

    out = tmp_path / "run"
    out.mkdir()
    lock = store.RunLock(out)
    assert lock.acquire()  # another training holds the directory
    try:
        from myomorph.rl import MPOConfig, train

        with pytest.raises(RunLocked, match="being computed"):
            train(
                "Pendulum-v1",
                MPOConfig(parallel=1, sequential=1),
                steps=100,
                out_dir=out,
                epoch_steps=100,
                test_episodes=0,
                verbose=False,
            )
        assert main(_train_args(tmp_path, out=out)) == 2
        assert "being computed" in capsys.readouterr().err
    finally:
        lock.release()
    assert not (out / "metrics.csv").exists() and not (out / "checkpoint.pkl").exists()
    assert main(_train_args(tmp_path, out=out)) == 0  # free again: it trains


def test_out_in_an_unwritable_place(tmp_path, capsys):
    import shutil
    import subprocess

    parent = tmp_path / "readonly"
    parent.mkdir()
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(parent)], capture_output=True).returncode:
        pytest.skip("chattr +i is not available here")
    try:
        _one_line_exit_2(capsys, _train_args(tmp_path, out=parent / "run"), "--out")
        _one_line_exit_2(capsys, _train_args(tmp_path, out=parent), "--out")
    finally:
        subprocess.run(["chattr", "-i", str(parent)])
    assert list(parent.iterdir()) == []
