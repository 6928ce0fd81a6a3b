"""scripts/ledger.py: what a results root keeps under version control."""

import importlib.util
import shutil
from pathlib import Path

import pytest
import torch

from myomorph.rl import MPOConfig, train
from myomorph.rundir import run_in_dir, store
from myomorph.rundir.context import read_checkpoint

torch.set_num_threads(1)

SCRIPT = Path(__file__).parents[1] / "scripts" / "ledger.py"
TINY = dict(
    parallel=1,
    sequential=2,
    actor_sizes=[16],
    critic_sizes=[16],
    steps_before_batches=50,
    steps_between_batches=20,
    batch_iterations=2,
    batch_size=16,
    buffer_size=1_000,
    num_samples=4,
    critic_num_samples=4,
)


@pytest.fixture(scope="module")
def ledger():
    spec = importlib.util.spec_from_file_location("ledger_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _oc_run(run_dir: Path) -> None:
    def learner(config, run):
        run.save_checkpoint({"generation": 3})
        return {"best_cost": 1.0}

    record = dict(run_id=run_dir.name, learner="toy", seed=1, cell={}, config={})
    run_in_dir(run_dir, record, learner)


def test_a_root_keeps_finished_runs_and_slim_trainings_only(tmp_path, ledger):
    sweep = tmp_path / "study-medium"
    sweep.mkdir()
    (sweep / "sweep.json").write_text("{}")
    (sweep / "spec.toml").write_text("name = 'study'\n")
    mpo = sweep / "mpo_s1"
    train("Pendulum-v1", MPOConfig.from_dict(TINY), steps=100, epoch_steps=100, test_episodes=1, out_dir=mpo)
    fat = (mpo / store.CHECKPOINT).stat().st_size
    _oc_run(sweep / "oc_s1")
    shutil.copytree(mpo, sweep / "mpo_s2")
    (sweep / "mpo_s2" / store.RESULT).unlink()  # an unfinished run
    (sweep / "oc_s1" / store.LOCK).write_text("")

    listed = ledger.archived_files(tmp_path, slim=False)
    assert (mpo / store.CHECKPOINT).stat().st_size == fat  # a dry run changes nothing
    kept = ledger.archived_files(tmp_path, slim=True)
    assert kept == listed
    names = {str(p.relative_to(tmp_path)) for p in kept}
    assert {"study-medium/sweep.json", "study-medium/spec.toml"} <= names
    assert not any(n.startswith("study-medium/mpo_s2") for n in names)  # unfinished: computed again
    assert "study-medium/oc_s1/result.json" in names
    assert "study-medium/oc_s1/checkpoint.pkl" not in names  # a finished OC run never reads it
    assert "study-medium/oc_s1/lock" not in names
    assert {"study-medium/mpo_s1/checkpoint.pkl", "study-medium/mpo_s1/policy.pt"} <= names
    assert (mpo / store.CHECKPOINT).stat().st_size < fat
    assert "replay" not in read_checkpoint(mpo / store.CHECKPOINT)["state"]["agent"]
