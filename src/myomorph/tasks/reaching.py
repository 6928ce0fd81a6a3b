"""Precise and fast point-reaching with the hand (paper Suppl. D, RL tasks).

Reward per control step (paper text, with the sign of the released code):

    r = -lambda_1 (d + log(d + eps^2)) - lambda_2 mean(u^2) - 2

* ``distance="euclidean"`` (default, paper text): d = |hand - goal|, eps = 1e-4.
* ``distance="mse"`` (the released code): d = mean over x, y, z of (hand - goal)^2.

As printed, the paper's ``d - log(d + eps^2)`` would reward moving away from the goal (it is
minimal at d = 1 m); the released code has ``d + log(...)``, which we use. u is the control
vector the morphology received (muscle stimulations or normalised torque commands), so the effort
term has the same definition for every morphology.

``ArmReachFast`` also terminates when d_euclid < 0.05 m; the released code then adds a bonus of
+10 (``reach_bonus``; 0 in the paper text and by default). Both end after 1000 control steps
(10 s), the paper's episode length (the released configuration used 500).

Goals are drawn uniformly in x in [-0.2, 0.15], y in [0.5, 0.65] (z = 0); the arm starts at
q = 0 with qvel ~ N(0, 0.01^2).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from myomorph.checks import number, numbers
from myomorph.models.base import BodyModel
from myomorph.tasks.base import StepResult, Task
from myomorph.terms import ObsTerm


class Reaching(Task):
    """Point-reaching toward a goal sampled in a rectangle.

    Args:
        variant: ``"precise"`` (no early termination) or ``"fast"`` (ends within 5 cm).
        distance: ``"euclidean"`` (paper) or ``"mse"`` (released code).
        eps: inside the log, as eps^2 (paper: 1e-4).
        lambda_dist, lambda_effort, constant: the reward weights (0.1, 1e-4, -2).
        reach_distance: termination radius for the fast variant (m).
        reach_bonus: reward added on reaching (fast variant; released code: 10).
        goal_low, goal_high: the goal rectangle (x, y) in m.
        qvel_noise: standard deviation of the initial joint velocities (rad/s).
    """

    name = "reaching"

    def __init__(
        self,
        variant: str = "precise",
        distance: str = "euclidean",
        eps: float = 1e-4,
        lambda_dist: float = 0.1,
        lambda_effort: float = 1e-4,
        constant: float = -2.0,
        reach_distance: float = 0.05,
        reach_bonus: float = 0.0,
        goal_low: tuple[float, float] = (-0.2, 0.5),
        goal_high: tuple[float, float] = (0.15, 0.65),
        qvel_noise: float = 0.01,
    ) -> None:
        if variant not in ("precise", "fast"):
            raise ValueError(f"reaching: unknown variant {variant!r}; choose 'precise' or 'fast'")
        if distance not in ("euclidean", "mse"):
            raise ValueError(f"reaching: unknown distance {distance!r}; choose 'euclidean' or 'mse'")
        self.variant, self.distance = variant, distance
        self.eps2 = number("reaching", "eps", eps, positive=True) ** 2
        self.lambda_dist = number("reaching", "lambda_dist", lambda_dist)
        self.lambda_effort = number("reaching", "lambda_effort", lambda_effort)
        self.constant = number("reaching", "constant", constant)
        self.reach_distance = number("reaching", "reach_distance", reach_distance, positive=True)
        self.reach_bonus = number("reaching", "reach_bonus", reach_bonus)
        self.goal_low, self.goal_high = (
            numbers("reaching", "goal_low", goal_low),
            numbers("reaching", "goal_high", goal_high),
        )
        if self.goal_low.shape != (2,) or self.goal_high.shape != (2,) or np.any(self.goal_high < self.goal_low):
            raise ValueError("reaching: goal_low and goal_high must be (x, y) pairs with low <= high")
        self.qvel_noise = number("reaching", "qvel_noise", qvel_noise, minimum=0.0)
        self.goal = np.zeros(3)

    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        self._hand = model.site(body.sites["hand"]).id
        self._mocap = model.body("goal").mocapid[0]

    def reset(self, model, data, rng) -> None:
        self.goal = np.array([*rng.uniform(self.goal_low, self.goal_high), 0.0])
        data.mocap_pos[self._mocap] = self.goal
        data.qvel[:] = rng.normal(0.0, self.qvel_noise, size=model.nv)

    def set_goal(self, model, data, goal) -> None:
        """Fix the goal at (x, y) (or (x, y, z)) instead of the sampled one."""
        goal = np.asarray(goal, dtype=float)
        if goal.shape not in ((2,), (3,)) or not np.isfinite(goal).all():
            raise ValueError(f"reaching: a goal is (x, y) or (x, y, z), got {goal!r}")
        self.goal = np.array([goal[0], goal[1], goal[2] if goal.size == 3 else 0.0])
        data.mocap_pos[self._mocap] = self.goal

    def obs_terms(self) -> list[ObsTerm]:
        return [ObsTerm("goal_position", 3), ObsTerm("hand_position", 3)]

    def observe(self, model, data) -> list[np.ndarray]:
        return [self.goal, data.site_xpos[self._hand]]

    def evaluate(self, model, data, control) -> StepResult:
        # plain floats and math: this runs at every control step
        delta = data.site_xpos[self._hand] - self.goal
        squared = float(delta @ delta)
        euclid = math.sqrt(squared)
        d = euclid if self.distance == "euclidean" else squared / 3.0
        terms = {
            "distance": -self.lambda_dist * (d + math.log(d + self.eps2)),
            "effort": -self.lambda_effort * float(control @ control) / control.size,
            "constant": self.constant,
        }
        reached = self.variant == "fast" and euclid < self.reach_distance
        if reached and self.reach_bonus:
            terms["reach_bonus"] = self.reach_bonus
        return StepResult(sum(terms.values()), terms, reached, {"distance": euclid, "reached": reached})

    def get_state(self) -> np.ndarray:
        return self.goal.copy()

    def set_state(self, state: np.ndarray) -> None:
        self.goal = np.array(state, dtype=float)
