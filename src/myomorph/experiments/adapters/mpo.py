"""The ``mpo`` learner of the experiment runner: one MPO training run per runner run.

The trainer writes straight into the run directory through the runner's ``RunContext``
(``metrics.csv``: one row per epoch, the learning curve of ``test_return_mean`` against
``step``; ``checkpoint.pkl``, resumed exactly), like every other learner. The policy loads
with ``myomorph.rl.load_policy(run_dir)`` or ``myomorph play RUN_DIR``.
"""

from __future__ import annotations

import gymnasium as gym

from myomorph.envs import agent_preset
from myomorph.experiments.learners import learner
from myomorph.rl.config import MPOConfig, TrainSchedule
from myomorph.rl.policy_file import BEST_POLICY, POLICY
from myomorph.rl.trainer import REPORT, train
from myomorph.rundir import store

MPO_DEFAULTS = {
    # the env: either env_id, or task + morphology (env_id = myomorph/<task>-<morphology>-v0)
    "env_id": "",
    "task": "",
    "morphology": "",
    # e.g. "paper": start the agent from the domain's preset for (task, morphology), then apply "agent"
    "agent_preset": "",
    "env_kwargs": None,  # free-form tables (None: not type-checked by the runner)
    "agent": None,  # MPOConfig overrides, checked by MPOConfig.from_dict
    **TrainSchedule().to_dict(),  # steps, epoch_steps, test_episodes, checkpoint_every
    "verbose": False,
    # after training: fixed-goal evaluation without and with these loads, e.g.
    # [{"kind": "dynamic", "mass": 1.5}, {"kind": "chaotic", "mass": 1.0}] (robustness.npz)
    "robustness": None,
    "robustness_goals": 10,
}


def training_config(config: dict) -> dict:
    """The training settings of a learner config (env id and agent preset resolved).

    Returns ``{"env_id", "env_kwargs", "agent", "verbose", <TrainSchedule fields>}``.
    """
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
    skip = {"task", "morphology", "agent_preset", *EVALUATION_KEYS}
    out = {k: v for k, v in config.items() if k not in skip and v is not None}
    out.update(env_id=env_id, agent=agent)
    return out


#: Keys a spec may set that are absent from a run's config at their default, so that adding
#: them changed no run id: ``robustness_policy``, the policy the robustness evaluation reads
#: (``"last"``: the latest, as every run before the key did; ``"best"``: the best epoch's, the
#: paper's choice; a run trained before the trainer kept it falls back to the last, and its
#: result says so).
MPO_OPTIONAL = {"robustness_policy": "last"}
#: The keys of MPO_DEFAULTS that act after training only (the training ignores them).
EVALUATION_KEYS = ("robustness", "robustness_goals", "robustness_policy")
#: What a finished training leaves that resuming it needs (the trainer's checkpoint, its
#: metrics rows and the policy files), and the versions it ran with.
TRAINING_FILES = (store.CHECKPOINT, store.METRICS, POLICY, BEST_POLICY, store.VERSIONS)


@learner(
    defaults=MPO_DEFAULTS,
    report=REPORT,
    trains_as="mpo",
    evaluation_keys=EVALUATION_KEYS,
    training_files=TRAINING_FILES,
    optional=MPO_OPTIONAL,
)
def run_mpo(config: dict, run) -> dict:
    """Train MPO as the config says (keys of ``MPO_DEFAULTS``), resuming if interrupted."""
    settings = training_config(config)
    schedule = TrainSchedule.from_dict({k: settings[k] for k in TrainSchedule().to_dict()})
    result = train(
        settings["env_id"],
        MPOConfig.from_dict(settings["agent"]),
        env_kwargs=settings.get("env_kwargs", {}),
        verbose=bool(settings["verbose"]),
        run=run,
        **schedule.to_dict(),
    )
    result = {k: v for k, v in result.items() if k != "env_state"}
    if config["robustness"] is not None:
        from myomorph.rl import robustness

        which = config.get("robustness_policy", MPO_OPTIONAL["robustness_policy"])
        choice = robustness.policy_choice(run.run_dir, which)
        rollouts = robustness.evaluate_run(
            run.run_dir, config["robustness"], config["robustness_goals"], which=choice["policy"]
        )
        robustness.save(rollouts, run.run_dir / "robustness.npz")
        result["robustness"] = robustness.summary(rollouts)
        result["robustness_policy"] = choice
    return result
