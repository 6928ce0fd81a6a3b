"""Hopping learners: MPO training (the ``mpo`` learner, unchanged) followed by an evaluation.

* ``mpo-forces`` (paper Fig. 10): after training, the deterministic policy plays
  ``forces_episodes`` episodes per force level of ``forces_sigmas`` with
  :class:`~myomorph.perturbations.RandomForces` (p ``forces_p`` on ``forces_joints``), and COM
  traces; written to ``forces.npz`` (:mod:`myomorph.studies.hopping`), drawn by ``myomorph
  forces SWEEP_DIR``.
* ``mpo-peaks`` (paper Suppl. Fig. 12): after training, the policy plays ``peak_episodes``
  episodes and the largest |joint torque| per controlled joint is written to
  ``peak_torques.json``; ``python -m myomorph.studies.hopping_fmax SWEEP_DIR`` turns them into
  the torque sweep whose tau_max per joint is what the muscle policy used.

Both accept every key of the ``mpo`` learner; the extra keys are removed before training, so a
run trains exactly as ``mpo`` would with the same keys.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from myomorph.experiments.learners import get_learner, learner, learner_defaults, learner_report_defaults

FORCES_KEYS = {
    "forces_sigmas": [0.0, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0],
    "forces_episodes": 100,
    "forces_p": 0.05,
    "forces_joints": ["hip", "knee", "ankle"],
    "forces_root": False,
    "forces_trace_episodes": 5,
    "forces_seed": 10_000,
}
PEAK_KEYS = {"peak_episodes": 10, "peak_seed": 20_000}


def _mpo():
    return get_learner("mpo")


def _trains_as_mpo(extra: dict) -> dict:
    """The ``learner`` annotation of an evaluation after ``mpo``'s training: its keys and
    ``mpo``'s own evaluation keys act after training, so the training is ``mpo``'s."""
    mpo = _mpo()
    return dict(trains_as="mpo", evaluation_keys=(*mpo.evaluation_keys, *extra), training_files=mpo.training_files)


def _policy_dir(run_dir: Path) -> Path:
    """Where the trained policy of an ``mpo`` run lives (its ``mpo/`` folder, if it has one)."""
    return run_dir / "mpo" if (run_dir / "mpo").is_dir() else run_dir


def _env_of(config: dict) -> tuple[str, dict]:
    env_id = config["env_id"] or f"myomorph/{config['task']}-{config['morphology']}-v0"
    return env_id, dict(config.get("env_kwargs") or {})


def _train(config: dict, run, extra: dict) -> tuple[dict, object]:
    from myomorph.rl import load_policy

    mpo_config = {k: v for k, v in config.items() if k not in extra}
    result = _mpo()(mpo_config, run)
    return result, load_policy(_policy_dir(run.run_dir))


@learner(
    defaults={**learner_defaults(_mpo()), **FORCES_KEYS},
    report=learner_report_defaults(_mpo()),
    **_trains_as_mpo(FORCES_KEYS),
)
def run_mpo_forces(config: dict, run) -> dict:
    """Train MPO, then evaluate the policy on the random-force grid (``forces.npz``)."""
    from myomorph.studies import hopping

    result, policy = _train(config, run, FORCES_KEYS)
    env_id, env_kwargs = _env_of(config)
    out = hopping.evaluate_forces(
        policy,
        env_id,
        env_kwargs,
        sigmas=config["forces_sigmas"],
        episodes=config["forces_episodes"],
        seed=config["forces_seed"],
        p=config["forces_p"],
        joints=tuple(config["forces_joints"]),
        root=config["forces_root"],
        trace_episodes=config["forces_trace_episodes"],
    )
    hopping.save(out, run.run_dir / "forces.npz")
    result["forces_relative"] = [float(x) for x in out["relative"]]
    result["forces_sigmas"] = [float(s) for s in out["sigmas"]]
    return result


def peak_torques(policy, env_id: str, env_kwargs: dict, episodes: int, seed: int) -> dict:
    """Largest |joint torque| (N m) per controlled joint over ``episodes`` deterministic episodes."""
    import gymnasium as gym

    env = gym.make(env_id, **env_kwargs)
    joints = list(env.unwrapped.body.joints)
    peak = np.zeros(len(joints))
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if info.get("diverged"):
                break
            peak = np.maximum(peak, np.abs(info["actuator"]["joint_torque"]))
            done = terminated or truncated
    env.close()
    return dict(zip(joints, peak.tolist()))


@learner(
    defaults={**learner_defaults(_mpo()), **PEAK_KEYS},
    report=learner_report_defaults(_mpo()),
    **_trains_as_mpo(PEAK_KEYS),
)
def run_mpo_peaks(config: dict, run) -> dict:
    """Train MPO, then record the policy's peak joint torques (``peak_torques.json``)."""
    result, policy = _train(config, run, PEAK_KEYS)
    env_id, env_kwargs = _env_of(config)
    peaks = peak_torques(policy, env_id, env_kwargs, config["peak_episodes"], config["peak_seed"])
    path = run.run_dir / "peak_torques.json"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"env_id": env_id, "env_kwargs": env_kwargs, "peak_torques": peaks}, indent=1))
    tmp.replace(path)
    result["peak_torques"] = peaks
    return result
