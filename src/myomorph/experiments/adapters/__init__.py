"""Learner adapters: the runner's ``fn(config, run)`` for each learner package."""
