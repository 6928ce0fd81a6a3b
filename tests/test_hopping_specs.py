"""The hopping studies' specs expand (full and quick) into valid runs with the stated presets."""

import pytest

from myomorph.envs import agent_preset
from myomorph.experiments.hpo import _cell, load_hpo
from myomorph.experiments.spec import load_spec
from myomorph.rl.config import MPOConfig


@pytest.mark.parametrize(
    "name, learner, preset, runs, quick_runs",
    [
        ("fig3_rl_hopping", "mpo", "released-code", 16, 2),
        ("fig10_hopping_forces", "mpo-forces", "perturbation", 16, 2),
        ("fig12_hopping_fmax", "mpo-peaks", "released-code", 32, 2),
    ],
)
def test_hopping_specs_expand(name, learner, preset, runs, quick_runs):
    spec = load_spec(name)
    full, quick = spec.expand(), spec.expand(quick=True)
    assert spec.learner == learner and len(full) == runs and len(quick) == quick_runs
    for run in full + quick:
        assert run.config["task"] == "BipedHop" and run.config["agent_preset"] == preset
        MPOConfig.from_dict(
            {**agent_preset("BipedHop", run.config["morphology"], preset), **(run.config["agent"] or {})}
        )
    assert {r.seed for r in full} == set(range(1, 9))
    assert max(r.config["steps"] for r in quick) <= 10_000


def test_fig10_grid_and_fig12_fmax_grid():
    forces = load_spec("fig10_hopping_forces").expand()[0].config
    assert forces["forces_sigmas"][0] == 0.0 and forces["forces_episodes"] == 100
    assert forces["forces_joints"] == ["hip", "knee", "ankle"] and forces["forces_p"] == 0.05
    assert forces["steps"] == 15_000_000
    fmax = {r.config["env_kwargs"]["morphology_kwargs"]["f_max"] for r in load_spec("fig12_hopping_fmax").expand()}
    assert 5000.0 in fmax and len(fmax) == 4


@pytest.mark.parametrize("morph", ["muscle", "torque"])
def test_hopping_hpo_specs(morph):
    spec = load_hpo(f"fig14_hpo_hopping_{morph}")
    assert (spec.sets, spec.elite, spec.iterations) == (20, 10, 5)
    assert spec.base["steps"] == 5_000_000 and spec.base["morphology"] == morph
    cell = _cell(spec.base, {"agent.lr_actor": 1e-3, "agent.clip_actor": 1e-5})
    config = {**agent_preset("BipedHop", morph, spec.base["agent_preset"]), **cell["agent"]}
    assert MPOConfig.from_dict(config).lr_actor == 1e-3
    quick = load_hpo(f"fig14_hpo_hopping_{morph}", quick=True)
    assert quick.sets * quick.iterations <= 6 and quick.base["steps"] <= 5000
