"""Tasks: initial state, goal sampling, reward terms and termination."""

from myomorph.tasks.base import StepResult, Task
from myomorph.tasks.reaching import Reaching
from myomorph.tasks.smooth_reach import SmoothReach, smooth_reach_cost
from myomorph.tasks.ball_hit import BallHit, ball_hit_cost

__all__ = ["StepResult", "Task", "Reaching", "SmoothReach", "smooth_reach_cost", "BallHit", "ball_hit_cost"]
