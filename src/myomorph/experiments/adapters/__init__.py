"""Learner adapters: the runner's view of optim and rl (config dict + RunContext -> result).

Each module holds one learner of :data:`myomorph.experiments.learners.LEARNERS`; optim and rl
never import the runner.
"""
