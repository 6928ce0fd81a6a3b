"""The F_max study's matched torque sweep (Suppl. Fig. 12) is generated from saved peak torques."""

import json

import pytest

from myomorph.experiments.spec import parse_spec
from myomorph.studies.hopping_fmax import matched_tau_max, torque_spec

JOINTS = ("lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")


def _run(root, name, f_max, seed, peaks):
    run = root / name
    run.mkdir()
    config = {
        "task": "BipedHop",
        "morphology": "muscle",
        "agent_preset": "released-code",
        "env_id": "",
        "env_kwargs": {"morphology_kwargs": {"f_max": f_max}},
        "agent": {"parallel": 1},
        "steps": 6000,
        "epoch_steps": 3000,
        "test_episodes": 1,
        "peak_episodes": 2,
        "peak_seed": 1,
        "robustness": None,
    }
    (run / "config.json").write_text(json.dumps({"spec": "fig12_hopping_fmax", "seed": seed, "config": config}))
    (run / "peak_torques.json").write_text(json.dumps({"peak_torques": dict(zip(JOINTS, peaks))}))


def test_matched_tau_max_is_the_largest_peak_per_fmax_and_joint(tmp_path):
    sweep = tmp_path / "fig12_hopping_fmax"
    sweep.mkdir()
    _run(sweep, "a", 2000.0, 1, [10, 20, 30, 40, 21, 29, 41])
    _run(sweep, "b", 2000.0, 2, [15, 18, 35, 38, 18, 35, 38])
    _run(sweep, "c", 5000.0, 1, [100, 200, 300, 400, 200, 300, 400])
    (sweep / "unfinished").mkdir()
    table = matched_tau_max(sweep)
    assert list(table) == [2000.0, 5000.0]
    # max over seeds, then the two legs share the larger peak
    assert [table[2000.0][j] for j in JOINTS] == [15, 21, 35, 41, 21, 35, 41]
    text, tau = torque_spec(sweep)
    spec = parse_spec(text, "generated")
    runs = spec.expand()
    assert spec.name == "fig12_hopping_fmax_torque" and spec.learner == "mpo" and len(runs) == 2 * 2
    by_tau = {tuple(r.config["env_kwargs"]["morphology_kwargs"]["tau_max"]) for r in runs}
    assert by_tau == {(15.0, 21.0, 35.0, 41.0, 21.0, 35.0, 41.0), (100.0, 200.0, 300.0, 400.0, 200.0, 300.0, 400.0)}
    assert all(r.config["morphology"] == "torque" and r.config["steps"] == 6000 for r in runs)


def test_no_finished_run_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="peak_torques.json"):
        matched_tau_max(tmp_path)


def test_only_the_runs_of_sweep_json_count(tmp_path):
    sweep = tmp_path / "fig12_hopping_fmax"
    sweep.mkdir()
    _run(sweep, "a", 2000.0, 1, [10, 20, 30, 40, 20, 30, 40])
    _run(sweep, "old", 2000.0, 1, [99, 99, 99, 99, 99, 99, 99])  # from an earlier spec: not listed
    (sweep / "sweep.json").write_text(json.dumps({"runs": [{"run_id": "a"}, {"run_id": "pending"}]}))
    assert [matched_tau_max(sweep)[2000.0][j] for j in JOINTS] == [10, 20, 30, 40, 20, 30, 40]
    text, _tau = torque_spec(sweep)
    assert list(parse_spec(text, "generated").seeds) == [1]
