"""The learner registry.

A learner is a plain function ``fn(config: dict, run: RunContext) -> dict``: it reads its
resolved config, does its work, logs rows with ``run.log_metrics``, checkpoints with
``run.save_checkpoint`` and resumes with ``run.load_checkpoint``, and returns a JSON-able dict
that becomes ``result.json``. It raises on failure (the runner records ``error.json``).

Learners are found by name in three ways, in this order:

1. registered with ``@register_learner("name", defaults=..., report=...)`` in a module that
   has been imported;
2. ``LAZY_LEARNERS``: name -> ``"module:function"``, imported on first use (so this package
   never imports ``myomorph.optim`` or ``myomorph.rl`` eagerly; a module found this way may
   also register itself under the name with the decorator);
3. a ``"module:function"`` path given directly as the learner name.

``defaults`` (optional) makes the learner's config typed: spec keys that are not in the
defaults are errors, values must have the default's type (an int is accepted for a float and
converted), and the resolved config is ``defaults`` updated by the spec. ``report`` (optional)
gives the report's default metrics, e.g. ``{"metrics": ["best_cost"], "x": "evaluations",
"logy": True}``.
"""

from __future__ import annotations

import copy
import importlib
from typing import Any, Callable

Learner = Callable[[dict, Any], dict]

LAZY_LEARNERS: dict[str, str] = {
    "cmaes": "myomorph.optim.oc:run_oc",
    "mpc": "myomorph.optim.mpc:run_mpc",
    "mpo": "myomorph.experiments.adapters.mpo:run_mpo",
    "toy-cmaes": "myomorph.experiments.toy:run_toy_cmaes",
}

_REGISTRY: dict[str, Learner] = {}


class LearnerError(LookupError):
    """An unknown learner, or one whose module cannot be imported."""


def _qualname(fn: Callable) -> str:
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def register_learner(name: str, *, defaults: dict | None = None,
                     report: dict | None = None) -> Callable[[Learner], Learner]:
    """Decorator: register ``fn`` under ``name`` (see the module docstring)."""

    def decorate(fn: Learner) -> Learner:
        old = _REGISTRY.get(name)
        if old is not None and _qualname(old) != _qualname(fn):
            raise LearnerError(f"learner {name!r} is already registered as {_qualname(old)}")
        fn.learner_name = name
        fn.defaults = copy.deepcopy(defaults) if defaults is not None else None
        fn.report_defaults = copy.deepcopy(report) if report is not None else None
        _REGISTRY[name] = fn
        return fn

    return decorate


def known_learners() -> list[str]:
    return sorted(set(_REGISTRY) | set(LAZY_LEARNERS))


def get_learner(name: str) -> Learner:
    """The learner function for ``name``; raises ``LearnerError`` naming it if unavailable."""
    if name in _REGISTRY:
        return _REGISTRY[name]
    target = LAZY_LEARNERS.get(name, name if ":" in name else None)
    if target is None:
        raise LearnerError(f"unknown learner {name!r} (known: {', '.join(known_learners())}; "
                           "or give 'module:function')")
    module, _, attr = target.partition(":")
    try:
        mod = importlib.import_module(module)
    except Exception as exc:
        raise LearnerError(f"learner {name!r}: cannot import {module!r} "
                           f"({type(exc).__name__}: {exc})") from exc
    if name in _REGISTRY:  # the module registered itself on import
        return _REGISTRY[name]
    fn = getattr(mod, attr, None)
    if not callable(fn):
        raise LearnerError(f"learner {name!r}: {module!r} has no function {attr!r}")
    return fn


def learner_defaults(fn: Learner) -> dict | None:
    return copy.deepcopy(getattr(fn, "defaults", None))


def learner_report_defaults(fn: Learner) -> dict:
    return copy.deepcopy(getattr(fn, "report_defaults", None) or {})
