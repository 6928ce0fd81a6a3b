"""Optimal control and MPC over batched rollouts (:mod:`myomorph.envs.batch` simulates them).

* :mod:`~myomorph.optim.controls`: knots every c seconds (the control resolution);
* :mod:`~myomorph.optim.problem`: env + parametrisation + simulator + cost;
* :mod:`~myomorph.optim.cmaes`: open-loop optimal control with CMA-ES, resumable;
* :mod:`~myomorph.optim.mpc`: CMA-ES warm start, then BOBYQA over a receding horizon.
"""

from myomorph.envs.batch import Trajectories  # lives in envs.batch; re-exported (the tasks' docstrings name it here)
from myomorph.optim.controls import KnotControls
from myomorph.optim.problem import ControlProblem, task_cost

__all__ = ["ControlProblem", "KnotControls", "Trajectories", "task_cost"]
