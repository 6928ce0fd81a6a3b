"""Runs shared between sweeps: a pending run adopts a finished run of the same computation,
or of the same training, from another sweep of the output root (myomorph.experiments.reuse)."""

import json

import numpy as np

import pytest

from myomorph.experiments import LEARNERS, load_spec, run_spec
from myomorph.experiments.learners import learner
from myomorph.envs import TASKS, env_defaults, make_env
from myomorph.experiments.reuse import adopt, finished_runs, run_key, training_key, without_env_defaults
from myomorph.experiments.store import read_events

TRAININGS = []  # (seed, steps) of every training the test learner computed


@learner(
    defaults={"steps": 3, "extra": 0.0},
    trains_as="test-train",
    evaluation_keys=("extra",),
    training_files=("checkpoint.pkl", "metrics.csv"),
)
def train_then_evaluate(config: dict, run) -> dict:
    """Trains (a checkpointed sum, one metrics row per step), then evaluates with ``extra``."""
    state = run.load_checkpoint()
    if state is None:
        state = {"step": 0, "w": 0.0}
    while state["step"] < config["steps"]:
        state["step"] += 1
        state["w"] += run.seed * state["step"]
        run.log_metrics({"step": state["step"], "w": state["w"]})
        run.save_checkpoint(state)
        if state["step"] == 1:
            TRAININGS.append((run.seed, config["steps"]))
    return {"w": state["w"], "score": state["w"] * config["extra"]}


SPEC = """
name = "{name}"
learner = "test-train"
seeds = [1, 2]
[base]
steps = {steps}
extra = {extra}
"""


@pytest.fixture
def test_learner(monkeypatch):
    monkeypatch.setitem(LEARNERS, "test-train", f"{__name__}:train_then_evaluate")
    TRAININGS.clear()


def sweep(tmp_path, name, steps=3, extra=1.0, **kwargs):
    path = tmp_path / f"{name}.toml"
    path.write_text(SPEC.format(name=name, steps=steps, extra=extra))
    lines = []
    result = run_spec(path, tmp_path / "out", backend="serial", log=lines.append, **kwargs)
    return result, lines


def test_the_same_run_in_another_sweep_is_adopted_not_computed(tmp_path, test_learner):
    first, _ = sweep(tmp_path, "a")
    assert first.ok and TRAININGS == [(1, 3), (2, 3)]
    second, lines = sweep(tmp_path, "b")
    assert second.ok and TRAININGS == [(1, 3), (2, 3)]  # nothing trained again
    for a, b in zip(first.runs, second.runs, strict=True):
        assert a.run_id == b.run_id  # the same config: the same id
        assert json.loads((b.dir / "result.json").read_text()) == json.loads((a.dir / "result.json").read_text())
        assert (b.dir / "metrics.csv").read_text() == (a.dir / "metrics.csv").read_text()
        assert json.loads((b.dir / "config.json").read_text())["spec"] == "b"  # its own record
        events = read_events(b.dir)
        assert [e["event"] for e in events][-2:] == ["done", "adopted"]
        assert events[-1]["kind"] == "run" and events[-1]["from"] == str(a.dir)
    assert sum("adopted the run of a/" in line for line in lines) == 2


def test_the_same_training_is_adopted_and_only_the_evaluation_computed(tmp_path, test_learner):
    first, _ = sweep(tmp_path, "a", extra=1.0)
    second, lines = sweep(tmp_path, "b", extra=2.5)
    assert second.ok and TRAININGS == [(1, 3), (2, 3)]  # the trainings were not repeated
    scratch, _ = sweep(tmp_path, "c", extra=2.5, reuse=False)  # the same sweep, computed
    assert TRAININGS == [(1, 3), (2, 3), (1, 3), (2, 3)]
    for a, b, c in zip(first.runs, second.runs, scratch.runs, strict=True):
        assert a.run_id != b.run_id  # other configs, other ids
        got = json.loads((b.dir / "result.json").read_text())
        assert got == json.loads((c.dir / "result.json").read_text())  # what computing it gives
        assert got["score"] == 2.5 * got["w"]
        kinds = [e.get("kind") for e in read_events(b.dir) if e["event"] == "adopted"]
        assert kinds == ["training"]
    assert sum("adopted the training of a/" in line for line in lines) == 2


def test_other_trainings_and_runs_with_work_of_their_own_are_not_adopted(tmp_path, test_learner):
    sweep(tmp_path, "a", steps=3)
    sweep(tmp_path, "b", steps=4)  # another training
    assert TRAININGS == [(1, 3), (2, 3), (1, 4), (2, 4)]
    result, lines = sweep(tmp_path, "b", steps=4)  # finished: skipped, nothing adopted
    assert result.ok and not any("adopted" in line for line in lines)
    (source,) = [s for s in finished_runs(tmp_path / "out") if s.dir.parent.name == "a"][:1]
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "metrics.csv").write_text("step\n1\n")
    record = json.loads((source.dir / "config.json").read_text())
    with pytest.raises(FileExistsError, match="work of its own"):
        adopt(record, busy, source, "run")


def test_shipped_specs_share_what_they_should():
    """The medium arm RL studies: Fig. 4's muscle and torque runs are Fig. 3's precise runs,
    Fig. 8's training is Fig. 3's (it only adds the load evaluation); the hopping force
    learner trains as mpo does."""
    fig3 = {r.run_id: r for r in load_spec("fig3_rl_reaching").expand(budget="medium")}
    fig4 = {r.run_id: r for r in load_spec("fig4_pd_rl").expand(budget="medium")}
    fig8 = {r.run_id: r for r in load_spec("fig8_robustness").expand(budget="medium")}

    def keys(r, of):
        return of(r.learner, r.seed, r.config)

    precise = {(r.config["morphology"], r.seed): r for r in fig3.values() if r.config["task"] == "ArmReachPrecise"}
    for r in fig4.values():
        if r.config["morphology"] in ("muscle", "torque"):
            assert keys(r, run_key) == keys(precise[r.config["morphology"], r.seed], run_key)
    for r in fig8.values():
        twin = precise[r.config["morphology"], r.seed]
        assert keys(r, run_key) != keys(twin, run_key)
        assert keys(r, training_key) == keys(twin, training_key)
    config = {**load_spec("fig3_rl_hopping").expand(budget="medium")[0].config}
    forces = {**config, "forces_episodes": 7}
    assert training_key("mpo-forces", 1, forces) == training_key("mpo", 1, config)
    assert training_key("mpo", 1, {**config, "steps": 5}) != training_key("mpo", 1, config)
    assert training_key("cmaes", 1, {}) is None  # no trains_as: no training to share


def test_the_30_nm_actuator_sweep_trains_only_the_low_pass_actuators_anew():
    """Suppl. Fig. 17 at the medium budget: muscle and torque train as Fig. 3's precise runs,
    PD as Fig. 4's (only the chaotic-load evaluation differs)."""
    trained = {
        training_key(r.learner, r.seed, r.config)
        for name in ("fig3_rl_reaching", "fig4_pd_rl")
        for r in load_spec(name).expand(budget="medium")
    }
    new = sorted(
        (r.config["morphology"], r.seed)
        for r in load_spec("actuators_30nm").expand(budget="medium")
        if training_key(r.learner, r.seed, r.config) not in trained
    )
    assert new == [("lowpass-fast", 1), ("lowpass-fast", 2), ("lowpass-slow", 1), ("lowpass-slow", 2)]


def test_the_time_step_ablations_5_ms_cell_is_fig3s_precise_run_and_its_1_ms_cell_is_new():
    """ArmMuJoCo's own time step spelled out in env_kwargs is the same computation as leaving it
    out (Suppl. Fig. 21's 5 ms cell at the medium budget is Fig. 3's precise runs)."""
    precise = {
        (r.config["morphology"], r.seed): run_key(r.learner, r.seed, r.config)
        for r in load_spec("fig3_rl_reaching").expand(budget="medium")
        if r.config["task"] == "ArmReachPrecise"
    }
    same, new = [], []
    for r in load_spec("timestep_ablation").expand(budget="medium"):
        twin = precise[r.config["morphology"], r.seed]
        (same if run_key(r.learner, r.seed, r.config) == twin else new).append(r.config["env_kwargs"]["timestep"])
    assert same == [0.005] * 4 and new == [0.001] * 4


def test_env_kwargs_that_spell_out_the_env_defaults_count_as_absent():
    base = {"task": "ArmReachPrecise", "morphology": "torque", "env_kwargs": None}
    spelled = {**base, "env_kwargs": {"timestep": 0.005, "frame_skip": 2}}
    assert without_env_defaults(spelled) == base
    assert without_env_defaults({**base, "env_kwargs": {}}) == base
    assert without_env_defaults({**base, "env_kwargs": {"timestep": 0.005, "frame_skip": 10}}) == {
        **base,
        "env_kwargs": {"frame_skip": 10},
    }
    morph = {"morphology_kwargs": {"gear": 2.0}}
    assert without_env_defaults({**base, "env_kwargs": {**morph, "frame_skip": 2}}) == {**base, "env_kwargs": morph}
    # ArmHill's own step is 1 ms: 5 ms there is not a default
    hill = {"task": "ArmHillSmoothReach", "env_kwargs": {"timestep": 0.005, "frame_skip": 2}}
    assert without_env_defaults(hill) == hill
    assert without_env_defaults({"env_kwargs": {"timestep": 0.005}}) == {"env_kwargs": {"timestep": 0.005}}


@pytest.mark.parametrize("task", sorted(TASKS))
def test_env_defaults_are_what_an_env_built_without_them_uses(task):
    """The independent check of treating spelled-out defaults as absent: the built env's step
    and frame skip are env_defaults', and spelling them out builds the same model."""
    morphology = TASKS[task].morphologies[0]
    plain = make_env(task, morphology)
    defaults = env_defaults(task)
    assert plain.model.opt.timestep == defaults["timestep"] and plain.frame_skip == defaults["frame_skip"]
    spelled = make_env(task, morphology, **defaults)
    assert spelled.frame_skip == plain.frame_skip
    for name in ("opt.timestep", "opt.integrator", "nq", "nu", "na"):
        obj_a, obj_b = plain.model, spelled.model
        for part in name.split("."):
            obj_a, obj_b = getattr(obj_a, part), getattr(obj_b, part)
        assert obj_a == obj_b, name


def test_spelled_out_env_defaults_give_the_same_trajectory():
    actions = np.random.default_rng(0).uniform(-1, 1, size=(50, 4))
    out = []
    for kwargs in ({}, env_defaults("ArmReachPrecise")):
        env = make_env("ArmReachPrecise", "muscle", **kwargs)
        env.reset(seed=3)
        out.append(np.array([env.step(a)[0] for a in actions]))
    np.testing.assert_array_equal(out[0], out[1])


def test_an_adoption_killed_half_way_leaves_the_run_as_it_was(tmp_path, test_learner):
    import shutil
    from unittest import mock

    first, _ = sweep(tmp_path, "a")

    calls = []

    def dying_copy(src, dst, **kwargs):
        calls.append(src)
        if len(calls) == 2:
            raise KeyboardInterrupt  # killed during the second file
        return shutil.copyfile(src, dst)

    with mock.patch("myomorph.experiments.reuse.shutil.copy2", dying_copy), pytest.raises(KeyboardInterrupt):
        sweep(tmp_path, "b")
    run_dir = tmp_path / "out" / "b" / first.runs[0].run_id
    # nothing half-copied where the runner would look: at most the lock file adopt held
    assert not run_dir.exists() or [p.name for p in run_dir.iterdir()] == ["lock"]
    second, lines = sweep(tmp_path, "b")  # the next invocation adopts cleanly
    assert second.ok and TRAININGS == [(1, 3), (2, 3)]
    assert not list((tmp_path / "out" / "b").glob(".*.adopting"))


def test_a_run_that_cannot_be_adopted_is_computed(tmp_path, test_learner):
    from unittest import mock

    sweep(tmp_path, "a")
    with mock.patch("myomorph.experiments.runner.adopt", side_effect=PermissionError("read-only")):
        second, lines = sweep(tmp_path, "b")
    assert second.ok and TRAININGS == [(1, 3), (2, 3)] * 2  # computed, not adopted
    assert sum("not adopted" in line and "read-only" in line for line in lines) == 2


def test_a_run_computed_under_other_body_defaults_is_not_adopted(tmp_path, test_learner):
    """A run id hashes the body defaults of its time: a source whose id no longer matches its
    record (a default changed since) is computed anew, not adopted."""
    first, _ = sweep(tmp_path, "a")
    config = first.runs[0].dir / "config.json"
    record = json.loads(config.read_text())
    record["run_id"] = record["run_id"].rsplit("-", 1)[0] + "-0123456789"  # hashed other defaults
    config.write_text(json.dumps(record))
    second, lines = sweep(tmp_path, "b")
    assert second.ok and TRAININGS == [(1, 3), (2, 3), (1, 3)]  # seed 1 computed again
    assert sum("adopted" in line for line in lines) == 1  # seed 2 adopted


def _unfinished_copy(tmp_path, status):
    """Sweep "a" finished; sweep "b" computed on its own, then its seed-1 run made unfinished
    again (``partial``: no result; ``failed``: and an error.json)."""
    first, _ = sweep(tmp_path, "a")
    sweep(tmp_path, "b", reuse=False)
    run_dir = tmp_path / "out" / "b" / first.runs[0].run_id
    (run_dir / "result.json").unlink()
    if status == "failed":
        (run_dir / "error.json").write_text(json.dumps({"type": "RuntimeError", "message": "boom"}))
    return first.runs[0].dir, run_dir


@pytest.mark.parametrize("status", ["partial", "failed"])
def test_an_unfinished_run_adopts_the_finished_computation_instead_of_resuming(tmp_path, test_learner, status):
    source, run_dir = _unfinished_copy(tmp_path, status)
    own = [e["event"] for e in read_events(run_dir)]
    result, lines = sweep(tmp_path, "b")
    assert result.ok
    assert json.loads((run_dir / "result.json").read_text()) == json.loads((source / "result.json").read_text())
    assert not (run_dir / "error.json").exists()
    events = read_events(run_dir)
    assert [e["event"] for e in events][-len(own) - 1 : -1] == own  # its own history is kept
    assert events[-1]["event"] == "adopted" and events[-1]["replaced"] == status
    assert events[-1]["from"] == str(source)
    assert sum(f"instead of resuming its {status} attempt" in line for line in lines) == 1


def test_a_failed_run_left_failed_is_not_replaced(tmp_path, test_learner):
    _, run_dir = _unfinished_copy(tmp_path, "failed")
    result, lines = sweep(tmp_path, "b", retry_failed=False)
    assert not any("adopted" in line for line in lines)
    assert (run_dir / "error.json").exists() and not (run_dir / "result.json").exists()


def test_a_run_computed_by_a_live_process_is_not_replaced(tmp_path, test_learner):
    from myomorph.rundir import store

    source_dir, run_dir = _unfinished_copy(tmp_path, "partial")
    (source,) = [s for s in finished_runs(tmp_path / "out") if s.dir == source_dir]
    record = json.loads((source_dir / "config.json").read_text())
    lock = store.RunLock(run_dir)
    assert lock.acquire()
    try:
        with pytest.raises(FileExistsError, match="being computed"):
            adopt(record, run_dir, source, "run", replace="partial")
        result, lines = sweep(tmp_path, "b")  # reported running, left alone
        assert not any("adopted" in line for line in lines)
    finally:
        lock.release()
    assert not (run_dir / "result.json").exists()
    (run_dir / "result.json").write_text("{}")  # finished meanwhile: never replaced
    with pytest.raises(FileExistsError, match="work of its own|finished meanwhile"):
        adopt(record, run_dir, source, "run", replace="partial")


def test_a_new_run_another_runner_has_just_started_is_not_adopted_over(tmp_path, test_learner):
    """Two runners over one root (two queues, one per core): one has just started a run (its
    record written, its lock held, no work yet) that the other finds adoptable; the other must
    leave it alone, not replace its directory under it."""
    from myomorph.rundir import store

    first, _ = sweep(tmp_path, "a")
    source_dir = first.runs[0].dir
    (source,) = [s for s in finished_runs(tmp_path / "out") if s.dir == source_dir]
    record = json.loads((source_dir / "config.json").read_text())
    run_dir = tmp_path / "out" / "b" / source_dir.name
    run_dir.mkdir(parents=True)
    (run_dir / "config.json").write_text(json.dumps({**record, "spec": "b"}))
    lock = store.RunLock(run_dir)
    assert lock.acquire()
    try:
        with pytest.raises(FileExistsError, match="being computed"):
            adopt(record, run_dir, source, "run")
        assert sorted(p.name for p in run_dir.iterdir()) == ["config.json", "lock"]
    finally:
        lock.release()
    adopt(record, run_dir, source, "run")  # its runner gone before any work: adopted
    assert json.loads((run_dir / "result.json").read_text()) == json.loads((source_dir / "result.json").read_text())
