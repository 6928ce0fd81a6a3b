"""MPO (Maximum a Posteriori Policy Optimisation) in PyTorch, with trainer and exact resume.

Public API:
    MPOConfig: typed hyperparameters (paper Table 4 / TonicRL defaults).
    TrainSchedule: steps, epoch steps, test episodes, checkpoint interval (their defaults).
    pendulum_config: settings suited to Gymnasium's Pendulum-v1.
    train: train on any Gymnasium env with a Box action space.
    evaluate: score a run's policy on seeded episodes.
    load_policy: restore a run's deterministic policy.
    run_training: one run from a plain dict, for experiment runners (resumes, reports).
"""

from myomorph.rl.agent import MPOAgent
from myomorph.rl.config import MPOConfig, TrainSchedule, pendulum_config
from myomorph.rl.play import Policy, evaluate, load_policy
from myomorph.rl.run import run_training
from myomorph.rl.trainer import train

__all__ = [
    "MPOAgent",
    "MPOConfig",
    "Policy",
    "TrainSchedule",
    "evaluate",
    "load_policy",
    "pendulum_config",
    "run_training",
    "train",
]
