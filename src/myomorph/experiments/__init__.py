"""Experiment sweeps: specs, the learner registry, the resumable runner and its backends.

Public API::

    run_spec(spec, out, quick=False, backend="process", workers=None, address=None) -> SweepResult
    load_spec(path_or_name) -> Spec;  Spec.expand(quick) -> list[RunSpec]
    LEARNERS: the one learner table (name -> "module:function");  get_learner(name)
    RunContext: run_dir, seed, run_id, quick, rng(), int_seed(), log_metrics(), save_checkpoint(),
                load_checkpoint(), progress()

Importing this package imports no learner, no Ray and no matplotlib.
"""

from .context import RunContext
from .learners import LAZY_LEARNERS, LEARNERS, LearnerError, get_learner, known_learners, learner, register_learner
from .runner import RunStatus, SweepResult, execute_run, run_spec
from .spec import RunSpec, Spec, SpecError, available_specs, load_spec, parse_spec

__all__ = [
    "LAZY_LEARNERS",
    "LEARNERS",
    "LearnerError",
    "RunContext",
    "RunSpec",
    "RunStatus",
    "Spec",
    "SpecError",
    "SweepResult",
    "available_specs",
    "execute_run",
    "get_learner",
    "known_learners",
    "learner",
    "load_spec",
    "parse_spec",
    "register_learner",
    "run_spec",
]
