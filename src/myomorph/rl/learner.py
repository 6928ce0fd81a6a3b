"""The ``mpo`` learner of the experiment runner: one MPO training run per runner run.

The trainer keeps its own files (``config.json``, ``log.csv``, ``checkpoint.pt``,
``result.json``) in the run's ``mpo/`` folder, so they never collide with the runner's; it
resumes exactly from its checkpoint there. When training ends, ``log.csv`` is copied to the run's
``metrics.csv`` for the report (learning curves of ``test_return_mean`` against ``steps``).
The policy loads with ``myomorph.rl.load_policy(run_dir / "mpo")`` or ``myomorph play RUN_DIR``.
"""

from __future__ import annotations

import shutil

import gymnasium as gym

from myomorph.envs import agent_preset
from myomorph.experiments.learners import register_learner
from myomorph.rl.run import run_training

MPO_DEFAULTS = {
    # the env: either env_id, or task + morphology (env_id = myomorph/<task>-<morphology>-v0)
    "env_id": "",
    "task": "",
    "morphology": "",
    # e.g. "paper": start the agent from the domain's preset for (task, morphology), then apply "agent"
    "agent_preset": "",
    "env_kwargs": None,  # free-form tables (None: not type-checked by the runner)
    "agent": None,  # MPOConfig overrides, checked by MPOConfig.from_dict
    "steps": 1_000_000,
    "epoch_steps": 20_000,
    "test_episodes": 5,
    "checkpoint_every": 1,
    "verbose": False,
    # after training: fixed-goal evaluation without and with these loads, e.g.
    # [{"kind": "dynamic", "mass": 1.5}, {"kind": "chaotic", "mass": 1.0}] (robustness.npz)
    "robustness": None,
    "robustness_goals": 10,
}

TRAIN_DIR = "mpo"


def training_config(config: dict) -> dict:
    """The ``run_training`` dict of a learner config (env id and agent preset resolved)."""
    env_id = config["env_id"]
    if config["task"] or config["morphology"]:
        if env_id or not (config["task"] and config["morphology"]):
            raise ValueError("mpo: give either env_id, or both task and morphology")
        env_id = f"myomorph/{config['task']}-{config['morphology']}-v0"
    if not env_id:
        raise ValueError("mpo: no env: set env_id, or task and morphology")
    agent = {}
    if config["agent_preset"]:
        # the preset comes from the env's domain, by (task family, morphology) of its registration
        kwargs = gym.spec(env_id).kwargs
        if "task" not in kwargs or "morphology" not in kwargs:
            raise ValueError(f"mpo: agent_preset needs a myomorph env, got {env_id!r}")
        try:
            agent.update(agent_preset(kwargs["task"], kwargs["morphology"], config["agent_preset"]))
        except ValueError as err:
            raise ValueError(f"mpo: agent_preset: {err}") from None
    agent.update(config["agent"] or {})
    skip = {"task", "morphology", "agent_preset", "robustness", "robustness_goals"}
    out = {k: v for k, v in config.items() if k not in skip and v is not None}
    out.update(env_id=env_id, agent=agent)
    return out


@register_learner("mpo", defaults=MPO_DEFAULTS,
                  report={"metrics": ["test_return_mean"], "x": "step", "logy": False})
def run_mpo(config: dict, run) -> dict:
    """Train MPO as the config says (see ``myomorph.rl.run.RUN_KEYS``), resuming if interrupted."""
    result = run_training(training_config(config), run.run_dir / TRAIN_DIR, run.seed)
    log = run.run_dir / TRAIN_DIR / "log.csv"
    if log.exists():
        shutil.copyfile(log, run.run_dir / "metrics.csv.tmp")
        (run.run_dir / "metrics.csv.tmp").replace(run.run_dir / "metrics.csv")
    result = {k: v for k, v in result.items() if k != "env_state"}
    if config["robustness"] is not None:
        from myomorph.rl import robustness

        rollouts = robustness.evaluate_run(run.run_dir / TRAIN_DIR, config["robustness"], config["robustness_goals"])
        robustness.save(rollouts, run.run_dir / "robustness.npz")
        result["robustness"] = robustness.summary(rollouts)
    return result
