"""Tasks: initial state, goal sampling, reward terms and termination."""

from myomorph.tasks.base import EpisodicCostTask, StepResult, Task
from myomorph.tasks.reaching import Reaching
from myomorph.tasks.smooth_reach import SmoothReach, smooth_reach_cost
from myomorph.tasks.ball_hit import BallHit, ball_hit_cost
from myomorph.tasks.hopping import Hopping

__all__ = [
    "EpisodicCostTask",
    "StepResult",
    "Task",
    "Reaching",
    "SmoothReach",
    "smooth_reach_cost",
    "BallHit",
    "ball_hit_cost",
    "Hopping",
]
