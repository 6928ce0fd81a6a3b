"""The learner table: the one place that names the runner's learners.

A learner is a plain function ``fn(config: dict, run: RunContext) -> dict``: it reads its
resolved config, does its work, logs rows with ``run.log_metrics``, checkpoints with
``run.save_checkpoint`` and resumes with ``run.load_checkpoint``, and returns a JSON-able dict
that becomes ``result.json``. It raises on failure (the runner records ``error.json``).

A spec names a learner by a key of :data:`LEARNERS` (``"module:function"``, imported on first
use, so this package imports no learner eagerly) or by a ``"module:function"`` path directly.
Adding a learner is one line here. The adapters live in :mod:`myomorph.experiments.adapters`
(they import optim and rl; optim and rl never import the runner).

A learner function may describe its config with the :func:`learner` decorator, which only
annotates the function (it registers nothing):

* ``config``: a typed config class (``from_dict``, ``defaults()``, e.g.
  :class:`myomorph.optim.config.OCConfig`): spec keys that are not fields are errors, values
  are type-checked, and every run's resolved config is validated by ``config.from_dict``;
* or ``defaults``: a dict; spec keys not in it are errors, values must have the default's type
  (an int is accepted for a float and converted);
* ``report``: the report's default metrics, e.g. ``{"metrics": ["best_cost"], "x":
  "evaluations", "logy": True}``;
* ``optional``: keys a spec may set beside ``defaults`` that stay out of a run's config (and
  so out of its id) unless set: a key added to a learner after runs were computed leaves
  their ids as they were;
* ``trains_as``, ``evaluation_keys``, ``training_files``: for a learner that trains and then
  evaluates, the learner whose training it runs (by name, e.g. ``"mpo"``), the config keys
  that only change the evaluation after training, and the files that hold the finished
  training (enough to resume it). Runs whose trainings are the same may then share one
  (:mod:`myomorph.experiments.reuse`).

The resolved config is the defaults updated by the spec.
"""

from __future__ import annotations

import copy
import importlib
from typing import Any, Callable

Learner = Callable[[dict, Any], dict]

#: name -> "module:function". The only registration path.
LEARNERS: dict[str, str] = {
    "cmaes": "myomorph.experiments.adapters.cmaes:run_cmaes",
    "mpc": "myomorph.experiments.adapters.mpc:run_mpc",
    "mpo": "myomorph.experiments.adapters.mpo:run_mpo",
    "mpo-forces": "myomorph.experiments.adapters.hopping:run_mpo_forces",
    "mpo-peaks": "myomorph.experiments.adapters.hopping:run_mpo_peaks",
    "toy-cmaes": "myomorph.experiments.toy:run_toy_cmaes",
}

#: The table's former name (kept for users of ``myomorph.experiments.LAZY_LEARNERS``).
LAZY_LEARNERS = LEARNERS


class LearnerError(LookupError):
    """An unknown learner, or one whose module cannot be imported."""


def learner(
    *,
    config: Any = None,
    defaults: dict | None = None,
    report: dict | None = None,
    trains_as: str | None = None,
    evaluation_keys: tuple[str, ...] = (),
    training_files: tuple[str, ...] = (),
    optional: dict | None = None,
) -> Callable[[Learner], Learner]:
    """Decorator: annotate a learner function with its config and report defaults, and what
    its training is (see the module docstring). It registers nothing: the name lives in
    :data:`LEARNERS`."""
    if config is not None and defaults is not None:
        raise ValueError("give a learner either a config class or a defaults dict, not both")
    if (evaluation_keys or training_files) and trains_as is None:
        raise ValueError("evaluation_keys and training_files describe a training: give trains_as too")
    if optional and (defaults is None or set(optional) & set(defaults)):
        raise ValueError("optional keys go beside a defaults dict, not in it")

    def decorate(fn: Learner) -> Learner:
        fn.config = config
        fn.defaults = copy.deepcopy(defaults) if defaults is not None else None
        fn.report_defaults = copy.deepcopy(report) if report is not None else None
        fn.trains_as = trains_as
        fn.evaluation_keys = tuple(evaluation_keys)
        fn.training_files = tuple(training_files)
        fn.optional_defaults = copy.deepcopy(optional or {})
        return fn

    return decorate


def register_learner(
    name: str, *, defaults: dict | None = None, report: dict | None = None
) -> Callable[[Learner], Learner]:
    """The former decorator: now :func:`learner` plus a check that ``LEARNERS[name]`` names
    this function (kept until the mpo adapter moves under ``experiments/adapters``)."""
    annotate = learner(defaults=defaults, report=report)

    def decorate(fn: Learner) -> Learner:
        where = f"{fn.__module__}:{fn.__qualname__}"
        if LEARNERS.get(name) != where:
            raise LearnerError(
                f"learner {name!r}: add {name!r}: {where!r} to "
                "myomorph.experiments.learners.LEARNERS (the one learner table)"
            )
        return annotate(fn)

    return decorate


def known_learners() -> list[str]:
    """The names of :data:`LEARNERS`."""
    return sorted(LEARNERS)


def get_learner(name: str) -> Learner:
    """The learner function for ``name`` (a table key or "module:function"); raises
    ``LearnerError`` naming it if unavailable."""
    target = LEARNERS.get(name, name if ":" in name else None)
    if target is None:
        raise LearnerError(
            f"unknown learner {name!r} (known: {', '.join(known_learners())}; or give 'module:function')"
        )
    module, _, attr = target.partition(":")
    try:
        mod = importlib.import_module(module)
    except Exception as exc:
        raise LearnerError(f"learner {name!r}: cannot import {module!r} ({type(exc).__name__}: {exc})") from exc
    fn = getattr(mod, attr, None)
    if not callable(fn):
        raise LearnerError(f"learner {name!r}: {module!r} has no function {attr!r}")
    return fn


def learner_config(fn: Learner) -> Any:
    """The learner's typed config class, or None."""
    return getattr(fn, "config", None)


def learner_defaults(fn: Learner) -> dict | None:
    """The learner's default config as a dict (from its config class or defaults), or None."""
    config = learner_config(fn)
    if config is not None:
        return config.defaults()
    return copy.deepcopy(getattr(fn, "defaults", None))


def learner_optional_defaults(fn: Learner) -> dict:
    """The learner's optional keys and their defaults (``{}`` if none): set by a spec, they
    join the run's config; unset, they are absent from it."""
    config = learner_config(fn)
    if config is not None and hasattr(config, "optional_defaults"):
        return dict(config.optional_defaults())
    return copy.deepcopy(getattr(fn, "optional_defaults", None) or {})


def learner_report_defaults(fn: Learner) -> dict:
    """The learner's report defaults (``{}`` if none)."""
    return copy.deepcopy(getattr(fn, "report_defaults", None) or {})
