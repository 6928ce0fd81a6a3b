"""Robustness of trained reaching policies to loads they never saw (paper Fig. 8, Suppl. E.5).

A policy reaches a fixed set of goals (drawn once from the training distribution) without a
load and with each perturbation (a dynamic load at the hand, a chaotic load on a cable); the hand
paths, joint angles, returns and final distances are saved per condition (``robustness.npz``),
which :mod:`myomorph.report.robustness` draws: hand paths in the arm's plane with the goals
marked and the unperturbed paths dashed, and the joint angles over time.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from myomorph.perturbations import ChaoticLoad, Perturbed, dynamic_load
from myomorph.tasks.reaching import Reaching


def fixed_goals(n: int = 10, seed: int = 0) -> np.ndarray:
    """``n`` goals (x, y) from the reaching task's rectangle, the same for every policy."""
    task = Reaching()
    return np.random.default_rng(seed).uniform(task.goal_low, task.goal_high, size=(n, 2))


def make_load(spec: dict):
    """A perturbation from a plain dict: ``{"kind": "dynamic"|"chaotic", "mass": kg, ...}``."""
    spec = dict(spec)
    kind = spec.pop("kind", None)
    if kind == "dynamic":
        return dynamic_load(**spec)
    if kind == "chaotic":
        return ChaoticLoad(**spec)
    raise ValueError(f"unknown load kind {kind!r}; choose 'dynamic' or 'chaotic'")


@dataclass
class Rollouts:
    """One condition's episodes, one per goal."""

    name: str
    goals: np.ndarray  # (G, 2)
    hand: np.ndarray  # (G, T + 1, 3)
    joints: np.ndarray  # (G, T + 1, n_joints)
    returns: np.ndarray  # (G,)
    final_distance: np.ndarray  # (G,)
    diverged: np.ndarray  # (G,)
    dt: float = 0.01  # the control step (s)


def run_goals(
    policy,
    env_id: str,
    env_kwargs: dict,
    goals: np.ndarray,
    load: dict | None = None,
    steps: int | None = None,
    seed: int = 0,
) -> Rollouts:
    """Roll a policy (obs -> action) out once per goal, optionally under a load."""
    env = gym.make(env_id, **(env_kwargs or {}))
    if load:
        env = Perturbed(env, make_load(load))
    inner = env.unwrapped
    if steps is None:
        steps = env.spec.max_episode_steps if env.spec and env.spec.max_episode_steps else 1000
    hand_site = inner.model.site(inner.body.sites["hand"]).id
    qadr = [inner.model.joint(j).qposadr[0] for j in inner.body.joints]
    G = len(goals)
    hand = np.full((G, steps + 1, 3), np.nan)
    joints = np.full((G, steps + 1, len(qadr)), np.nan)
    returns, final, diverged = np.zeros(G), np.zeros(G), np.zeros(G, dtype=bool)
    for g, goal in enumerate(goals):
        obs, info = env.reset(seed=seed + g, options={"goal": goal})
        hand[g, 0], joints[g, 0] = inner.data.site_xpos[hand_site], inner.data.qpos[qadr]
        for k in range(steps):
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            returns[g] += reward
            hand[g, k + 1], joints[g, k + 1] = inner.data.site_xpos[hand_site], inner.data.qpos[qadr]
            if terminated or truncated:
                diverged[g] = bool(info.get("diverged"))
                break
        final[g] = float(np.linalg.norm(inner.data.site_xpos[hand_site][:2] - np.asarray(goal)[:2]))
    env.close()
    return Rollouts(condition_name(load), np.asarray(goals), hand, joints, returns, final, diverged, inner.dt)


def condition_name(load: dict | None) -> str:
    """A condition's name in ``robustness.npz`` and the result's ``robustness`` table: ``none``
    without a load, else e.g. ``chaotic 2.14 kg`` (the mass as the spec writes it)."""
    return "none" if not load else f"{load['kind']} {load.get('mass', '')} kg".strip()


def save(rollouts: list[Rollouts], path: Path) -> None:
    """All conditions into one ``.npz`` (keys ``<i>_<field>`` and ``names``)."""
    arrays = {"names": np.array([r.name for r in rollouts]), "dt": np.array([r.dt for r in rollouts])}
    for i, r in enumerate(rollouts):
        for key in ("goals", "hand", "joints", "returns", "final_distance", "diverged"):
            arrays[f"{i}_{key}"] = getattr(r, key)
    np.savez(path, **arrays)


def load(path: Path) -> list[Rollouts]:
    """What :func:`save` wrote."""
    data = np.load(path)
    fields = ("goals", "hand", "joints", "returns", "final_distance", "diverged")
    return [
        Rollouts(str(name), *(data[f"{i}_{k}"] for k in fields), float(data["dt"][i]))
        for i, name in enumerate(data["names"])
    ]


def policy_choice(train_dir: Path, which: str = "last") -> dict:
    """Which policy of a trained run an evaluation reads, and what it is: ``{"policy": "last"}``,
    or ``{"policy": "best", "epoch", "step", "test_return_mean", "since_epoch"}`` (the best
    epoch's policy, as the paper evaluates). A run without ``policy_best.pt`` (trained before
    the trainer kept it) gets the last policy, and the answer says so (``"asked": "best"``,
    ``"reason"``)."""
    from myomorph.rl.play import policy_path
    from myomorph.rl.policy_file import read_policy_file

    path = policy_path(train_dir, which)
    if which == "last":
        return {"policy": "last"}
    if not path.exists():
        return {"policy": "last", "asked": which, "reason": f"the run has no {path.name} (trained before it was kept)"}
    header, _, _ = read_policy_file(path)
    return {"policy": which, **(header.get("trained") or {})}


def evaluate_run(
    train_dir: Path,
    loads: list[dict],
    n_goals: int = 10,
    goal_seed: int = 0,
    steps: int | None = None,
    which: str = "last",
) -> list[Rollouts]:
    """A trained run's policy (``which``: ``"last"`` or ``"best"``; a caller that wants the
    fallback of a run without a best policy passes :func:`policy_choice`'s answer) on the fixed
    goals, without a load and with each of ``loads``."""
    from myomorph.rl.play import load_policy

    policy = load_policy(train_dir, which)
    env_id, env_kwargs = policy.settings["env"], policy.settings["env_kwargs"]
    goals = fixed_goals(n_goals, goal_seed)
    return [run_goals(policy, env_id, env_kwargs, goals, load, steps) for load in [None, *loads]]


def summary(rollouts: list[Rollouts]) -> dict[str, dict[str, float]]:
    """Per condition: mean return, mean and max final hand-goal distance, diverged episodes."""
    return {
        r.name: {
            "return_mean": float(r.returns.mean()),
            "final_distance_mean": float(r.final_distance.mean()),
            "final_distance_max": float(r.final_distance.max()),
            "diverged": int(r.diverged.sum()),
        }
        for r in rollouts
    }
