"""The cmaes and mpc learners on the experiment runner (ArmHill smooth reaching, torque)."""

import json

import numpy as np
import pytest

from myomorph.experiments import parse_spec, run_spec

SPEC = """
name = "oc_test"
learner = "{learner}"
seeds = [1]
[base]
task = "ArmHillSmoothReach"
morphology = "torque"
generations = 3
popsize = 6
workers = 1
{extra}
"""


def _run(tmp_path, learner="cmaes", extra=""):
    spec = parse_spec(SPEC.format(learner=learner, extra=extra))
    result = run_spec(spec, tmp_path, backend="serial", log=None)
    assert result.ok, result
    run_dir = result.runs[0].dir
    return run_dir, json.loads((run_dir / "result.json").read_text())


def test_cmaes_learner_logs_checkpoints_and_resumes_exactly(tmp_path):
    run_dir, first = _run(tmp_path)
    assert first["generations"] == 3 and first["evaluations"] == 18
    rows = (run_dir / "metrics.csv").read_text().strip().splitlines()
    assert rows[0].startswith("generation,evaluations,best_cost") and len(rows) == 4
    assert np.load(run_dir / "best_controls.npy").shape == (90, 2)
    # a finished run is skipped; without its result it resumes from the last checkpoint
    (run_dir / "result.json").unlink()
    _, again = _run(tmp_path)
    assert again == first
    assert len((run_dir / "metrics.csv").read_text().strip().splitlines()) == 4


def test_cmaes_learner_rejects_unknown_keys(tmp_path):
    from myomorph.experiments import SpecError

    with pytest.raises(SpecError, match="populationsize"):
        parse_spec(SPEC.format(learner="cmaes", extra="populationsize = 3")).expand()


def test_mpc_learner_runs_and_reports_open_loop_and_closed_loop(tmp_path):
    run_dir, result = _run(tmp_path, "mpc", "t_pred = 0.05\nknot = 0.05\nmaxeval = 6\nload_mass = 1.0")
    assert result["mpc_evaluations"] > 0 and np.isfinite(result["mpc_cost"])
    traj = np.load(run_dir / "mpc_trajectory.npz")
    assert traj["qpos"].shape[0] == 91 and traj["controls"].shape == (90, 2)
    curve = traj["cost_over_time"]
    assert curve.shape == (90,) and curve[-1] == pytest.approx(result["mpc_cost"])
    assert np.all(np.diff(curve) >= -1e-9)  # smooth reaching's cost only accumulates
    from myomorph.report.mpc import plot_sweep

    assert plot_sweep(run_dir.parent).stat().st_size > 0


def test_a_run_whose_every_rollout_diverged_is_flagged_not_silently_done(tmp_path):
    _, result = _run(tmp_path, extra="[base.morphology_kwargs]\ntau_max = 1e6")
    assert result["diverged"] == result["evaluations"] == 18
    assert result["best_diverged"] is True
    assert result["final_angle_shoulder"] is None and result["final_angle_elbow"] is None
    assert result["best_cost"] == pytest.approx(1e6)  # the divergence penalty, not a plausible cost
    from myomorph.cli import main

    assert main(["report", str(tmp_path / "oc_test"), "--out", str(tmp_path / "page")]) == 0
    assert "## Diverged runs" in (tmp_path / "page" / "report.md").read_text()


def test_an_interrupted_mpc_run_resumes_its_closed_loop_where_it_stopped(tmp_path, monkeypatch):
    import myomorph.experiments.adapters.mpc as adapter

    extra = "t_pred = 0.05\nknot = 0.05\nmaxeval = 6\nload_mass = 1.0"
    _, straight = _run(tmp_path / "straight", "mpc", extra)
    closed_loop, started = adapter.closed_loop, []

    def interrupted(*args, on_step, resume, **kwargs):
        started.append(resume)

        def step(state):
            on_step(state)
            if state["step"] == 40 and resume is None:
                raise KeyboardInterrupt  # the first attempt is killed after 40 of 90 steps

        return closed_loop(*args, on_step=step, resume=resume, **kwargs)

    monkeypatch.setattr(adapter, "closed_loop", interrupted)
    spec = parse_spec(SPEC.format(learner="mpc", extra=extra))
    with pytest.raises(KeyboardInterrupt):
        run_spec(spec, tmp_path / "split", backend="serial", log=None)
    run_dir, again = _run(tmp_path / "split", "mpc", extra)
    assert started[0] is None and started[1]["step"] == 40
    assert (run_dir / "mpc.ckpt.pkl").exists()
    timing = ("mpc_wall_time",)
    assert {k: v for k, v in again.items() if k not in timing} == {k: v for k, v in straight.items() if k not in timing}
