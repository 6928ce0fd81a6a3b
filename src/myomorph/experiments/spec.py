"""Experiment specs (TOML), validated at load, expanded into runs (grid x seeds).

Example::

    name = "fig5_sigma"          # required; the sweep directory's name
    description = "..."
    learner = "cmaes"            # required; a registered name or "module:function"
    seeds = [1, 2, 3, 4, 5]      # required
    [base]                       # learner config shared by every run
    task = "ArmHillSmoothReach"
    generations = 100
    [grid]                       # cartesian product of these arrays
    morphology = ["muscle", "torque"]
    sigma = [0.05, 0.1, 0.2, 0.5, 0.7]
    [quick]                      # overrides applied with --budget quick (alias --quick):
    generations = 10             # "seeds", learner config keys (new value) or [grid] axes
    seeds = [1, 2]               # (new array)
    [medium]                     # the same for --budget medium (a few hours here at most)
    generations = 40
    [paper]                      # optional, for --budget paper: the paper's full budget,
                                 # [base] and [grid] as they are unless this table says more
    [report]                     # optional; defaults come from the learner
    metrics = ["best_cost"]      # metrics.csv columns to plot
    x = "evaluations"            # x column (default: the row number)
    lines = "morphology"         # grid axis drawn as coloured lines (default: morphology
    panels = ["sigma"]           #   if present, else the first axis); panels: the others
    logy = true

Each run's config is: learner defaults <- [base] <- ([quick] | [medium] | [paper]) <- grid cell;
its id is a readable prefix of the cell values and seed plus a hash of (learner, config, seed).
The sweep of budget ``paper`` is ``OUT/<name>``, the others ``OUT/<name>-<budget>``.
"""

from __future__ import annotations

import datetime
import hashlib
import itertools
import json
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .learners import get_learner, learner_config, learner_defaults, learner_optional_defaults

BUDGETS = ("quick", "medium", "paper")
TOP_KEYS = ("name", "description", "learner", "seeds", "base", "grid", *BUDGETS, "report")
REPORT_KEYS = {"metrics": list, "x": str, "lines": str, "panels": list, "logy": bool}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


class SpecError(ValueError):
    """An invalid experiment spec; the message names the file, the place and the key."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: what the runner executes and writes to ``config.json``."""

    run_id: str
    learner: str
    seed: int
    cell: dict
    config: dict
    spec: str

    def record(self) -> dict:
        return {
            "run_id": self.run_id,
            "spec": self.spec,
            "learner": self.learner,
            "seed": self.seed,
            "cell": self.cell,
            "config": self.config,
        }


@dataclass(frozen=True)
class Spec:
    name: str
    learner: str
    seeds: tuple[int, ...]
    description: str = ""
    base: dict = field(default_factory=dict)
    grid: dict = field(default_factory=dict)
    quick: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)
    medium: dict = field(default_factory=dict)
    paper: dict = field(default_factory=dict)
    source: str = "<spec>"
    text: str = ""
    cells: tuple[dict, ...] = ()  # explicit cells instead of the [grid] product (built in code, e.g. HPO)

    def budget_table(self, budget: str) -> dict:
        """The overrides of a budget (``quick``, ``medium``, ``paper``)."""
        return {"quick": self.quick, "medium": self.medium, "paper": self.paper}[check_budget(budget)]

    def sweep_name(self, quick: bool = False, budget: str | None = None) -> str:
        """Directory name of the sweep: ``<name>`` for the paper budget, ``<name>-quick`` /
        ``<name>-medium`` for the others."""
        budget = resolve_budget(quick, budget)
        return self.name if budget == "paper" else f"{self.name}-{budget}"

    def expand(self, quick: bool = False, budget: str | None = None) -> list[RunSpec]:
        """All runs (seed-major: every cell for the first seed, then the next seed...).

        ``budget`` (``quick``, ``medium``, ``paper``; ``quick=True`` is ``budget="quick"``)
        picks the override table. Imports the learner (its defaults type-check the config, its
        config class validates every run's); raises SpecError or LearnerError.
        """
        budget = resolve_budget(quick, budget)
        seeds, base, grid = list(self.seeds), dict(self.base), dict(self.grid)
        where_base = {k: f"[base].{k}" for k in base}
        where_grid = {k: f"[grid].{k}" for k in grid}
        fn = get_learner(self.learner)
        defaults, config_class = learner_defaults(fn), learner_config(fn)
        config0 = dict(defaults or {})
        if defaults is not None:
            # optional keys (absent from the resolved config at their default) may be set too
            defaults = {**defaults, **learner_optional_defaults(fn)}
        for table in BUDGETS:
            use = table == budget
            for key, value in self.budget_table(table).items():
                if key == "seeds":
                    if use:
                        seeds = value
                elif key in grid:
                    _check_axis_values(self, defaults, key, value, f"[{table}].{key}")
                    if use:
                        grid[key], where_grid[key] = value, f"[{table}].{key}"
                else:
                    _check_value(self, defaults, key, value, f"[{table}].{key}")  # checked always
                    if use:
                        base[key], where_base[key] = value, f"[{table}].{key}"
        for key, value in base.items():
            config0[key] = _check_value(self, defaults, key, value, where_base[key])
        if self.cells:
            if grid:
                raise SpecError(f"{self.source}: give explicit cells or a [grid], not both")
            combos = [
                {k: _check_value(self, defaults, k, v, f"cells[{i}].{k}") for k, v in c.items()}
                for i, c in enumerate(self.cells)
            ]
        else:
            axes = {k: _check_axis_values(self, defaults, k, vals, where_grid[k]) for k, vals in grid.items()}
            combos = [dict(zip(axes, values)) for values in itertools.product(*axes.values())]
        if config_class is not None:
            for cell in combos:
                try:
                    config_class.from_dict({**config0, **cell})
                except (KeyError, TypeError, ValueError) as exc:
                    where = "the run with " + ", ".join(f"{k}={v!r}" for k, v in cell.items()) if cell else "[base]"
                    raise _err(self, where, exc.args[0] if exc.args else str(exc)) from exc
        runs, seen = [], set()
        for seed in seeds:
            for cell in combos:
                config = {**config0, **cell}
                run = RunSpec(
                    run_id=run_id(self.learner, config, seed, cell, body_defaults(config)),
                    learner=self.learner,
                    seed=seed,
                    cell=cell,
                    config=config,
                    spec=self.name,
                )
                if run.run_id in seen:
                    raise SpecError(f"{self.source}: two runs with the same id {run.run_id}")
                seen.add(run.run_id)
                runs.append(run)
        return runs


def check_budget(budget: str) -> str:
    """``budget`` if it is one of :data:`BUDGETS`, else ValueError naming them."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r} (choose from {', '.join(BUDGETS)})")
    return budget


def resolve_budget(quick: bool = False, budget: str | None = None) -> str:
    """The budget of a ``quick`` flag and/or a ``budget`` name (default ``paper``)."""
    if budget is None:
        return "quick" if quick else "paper"
    check_budget(budget)
    if quick and budget != "quick":
        raise ValueError(f"--quick is --budget quick; it contradicts budget {budget!r}")
    return budget


def canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def body_defaults(config: dict) -> dict:
    """What the body's domain adds to a run of ``config`` (its task and morphology): the
    morphology's defaults on that body and the implementation a name maps to. Part of the run id,
    so a change of a body's defaults (a torque limit, a muscle rule) makes new runs instead of
    silently reusing finished ones; {} where the config names no registered task."""
    from myomorph.envs import TASKS

    entry = TASKS.get(config.get("task")) if isinstance(config.get("task"), str) else None
    morphology = config.get("morphology")
    if entry is None or not isinstance(morphology, str):
        return {}
    out = {}
    if entry.morphology_defaults.get(morphology):
        out["defaults"] = entry.morphology_defaults[morphology]
    override = entry.morphology_overrides.get(morphology)
    if override is not None:
        out["implementation"] = override if isinstance(override, str) else getattr(override, "__qualname__", "?")
    return out


def run_id(learner: str, config: dict, seed: int, cell: dict | None = None, body: dict | None = None) -> str:
    """``<cell values>_s<seed>-<10 hex of sha256(learner, config, seed[, body defaults])>``."""
    key = {"learner": learner, "config": config, "seed": seed, **({"body": body} if body else {})}
    digest = hashlib.sha256(canonical_json(key).encode()).hexdigest()[:10]
    parts = [_label(v) for v in (cell or {}).values()]
    prefix = "_".join([p for p in parts if p] + [f"s{seed}"])[:80]
    return f"{prefix}-{digest}"


def _label(value: Any) -> str:
    """A cell value in a run id: lists joined by "-", a negative number as "m<magnitude>" (a
    "-" sign would read as a separator: -600 and 600 got the same label before)."""
    if isinstance(value, (list, tuple)):
        return "-".join(_label(v) for v in value)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value < 0:
        return "m" + _label(-value)
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", str(value)).strip("-")


def _err(spec_or_source: Spec | str, where: str, problem: str) -> SpecError:
    source = spec_or_source.source if isinstance(spec_or_source, Spec) else spec_or_source
    return SpecError(f"{source}: {where}: {problem}")


def _type_name(value: Any) -> str:
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def _check_plain(source: str, where: str, value: Any) -> None:
    """Learner config values: TOML values that JSON can hold (no dates/times)."""
    if isinstance(value, (datetime.date, datetime.time)):
        raise _err(source, where, f"dates and times are not supported ({value!r})")
    if isinstance(value, list):
        for i, v in enumerate(value):
            _check_plain(source, f"{where}[{i}]", v)
    elif isinstance(value, dict):
        for k, v in value.items():
            _check_plain(source, f"{where}.{k}", v)


def _check_key(spec: Spec, defaults: dict | None, key: str, where: str) -> None:
    if defaults is not None and key not in defaults:
        raise _err(
            spec, where, f"unknown key {key!r} for learner {spec.learner!r} (known: {', '.join(sorted(defaults))})"
        )


def _check_value(spec: Spec, defaults: dict | None, key: str, value: Any, where: str) -> Any:
    """Check ``value`` for config ``key`` against the learner defaults; return it normalised."""
    if defaults is None:
        return value
    _check_key(spec, defaults, key, where)
    return _match_type(spec, defaults[key], value, where)


def _check_axis_values(spec: Spec, defaults: dict | None, key: str, values: list, where: str) -> list:
    _check_key(spec, defaults, key, where)
    return [_check_value(spec, defaults, key, v, f"{where}[{i}]") for i, v in enumerate(values)]


def _match_type(spec: Spec, default: Any, value: Any, where: str) -> Any:
    if default is None:
        return value
    if isinstance(default, float) and type(value) is int:
        return float(value)
    if type(value) is not type(default):
        raise _err(spec, where, f"expected {_type_name(default)} like {default!r}, got {_type_name(value)} {value!r}")
    if isinstance(default, dict):
        out = {}
        for k, v in value.items():
            if k not in default:
                raise _err(spec, f"{where}.{k}", f"unknown key (known: {', '.join(default)})")
            out[k] = _match_type(spec, default[k], v, f"{where}.{k}")
        return {**default, **out}
    return value


def _want(source: str, where: str, value: Any, typ: type, what: str) -> None:
    ok = isinstance(value, typ) and not (typ is int and isinstance(value, bool))
    if not ok:
        raise _err(source, where, f"expected {what}, got {_type_name(value)} {value!r}")


def parse_spec(text: str, source: str = "<spec>") -> Spec:
    """Parse and validate a spec from TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: invalid TOML: {exc}") from exc
    for key in data:
        if key not in TOP_KEYS:
            raise _err(source, "top level", f"unknown key {key!r} (allowed: {', '.join(TOP_KEYS)})")
    for key in ("name", "learner", "seeds"):
        if key not in data:
            raise _err(source, "top level", f"missing required key {key!r}")
    _want(source, "name", data["name"], str, "a string")
    if not _NAME.match(data["name"]):
        raise _err(source, "name", f"{data['name']!r} must be letters, digits, '_', '.', '-'")
    _want(source, "learner", data["learner"], str, "a string")
    _want(source, "description", data.get("description", ""), str, "a string")
    seeds = _check_seeds(source, "seeds", data["seeds"])
    tables = {}
    for key in ("base", "grid", *BUDGETS, "report"):
        tables[key] = data.get(key, {})
        _want(source, f"[{key}]", tables[key], dict, "a table")
    base, grid, report = (tables[k] for k in ("base", "grid", "report"))
    _check_plain(source, "[base]", base)
    for key, values in grid.items():
        _check_axis(source, f"[grid].{key}", values)
        if key in base:
            raise _err(source, f"[grid].{key}", "also set in [base]; set it in one place")
    for table in BUDGETS:
        for key, value in tables[table].items():
            where = f"[{table}].{key}"
            if key == "seeds":
                _check_seeds(source, where, value)
            elif key in grid:
                _check_axis(source, where, value)
            else:  # a learner config key; checked against the learner's defaults in expand()
                _check_plain(source, where, value)
    for key, value in report.items():
        if key not in REPORT_KEYS:
            raise _err(source, f"[report].{key}", f"unknown key (allowed: {', '.join(REPORT_KEYS)})")
        _want(source, f"[report].{key}", value, REPORT_KEYS[key], _type_name(REPORT_KEYS[key]()))
        if isinstance(value, list):
            for i, v in enumerate(value):
                _want(source, f"[report].{key}[{i}]", v, str, "a string")
    if "lines" in report and report["lines"] not in grid:
        raise _err(source, "[report].lines", f"{report['lines']!r} is not a [grid] axis")
    for i, axis in enumerate(report.get("panels", [])):
        if axis not in grid:
            raise _err(source, f"[report].panels[{i}]", f"{axis!r} is not a [grid] axis")
    return Spec(
        name=data["name"],
        learner=data["learner"],
        seeds=tuple(seeds),
        description=data.get("description", ""),
        base=base,
        grid=grid,
        quick=tables["quick"],
        report=report,
        source=source,
        text=text,
        medium=tables["medium"],
        paper=tables["paper"],
    )


def _check_seeds(source: str, where: str, seeds: Any) -> list[int]:
    _want(source, where, seeds, list, "a non-empty array of integers")
    if not seeds:
        raise _err(source, where, "expected a non-empty array of integers, got []")
    for i, s in enumerate(seeds):
        _want(source, f"{where}[{i}]", s, int, "an integer")
        if s < 0:
            raise _err(source, f"{where}[{i}]", f"seeds must be >= 0, got {s}")
    if len(set(seeds)) != len(seeds):
        raise _err(source, where, f"repeated seeds in {seeds}")
    return list(seeds)


def _check_axis(source: str, where: str, values: Any) -> None:
    _want(source, where, values, list, "a non-empty array")
    if not values:
        raise _err(source, where, "expected a non-empty array, got []")
    _check_plain(source, where, values)
    if len({canonical_json(v) for v in values}) != len(values):
        raise _err(source, where, f"repeated values in {values}")


SPECS_PACKAGE = "myomorph.experiments"


def shipped_spec_folder(subfolder: str = ""):
    """The package folder of the shipped specs, ``myomorph/experiments/specs/[subfolder]``."""
    folder = resources.files(SPECS_PACKAGE) / "specs"
    return folder / subfolder if subfolder else folder


def available_specs(subfolder: str = "") -> list[str]:
    """Names of the specs shipped in ``myomorph/experiments/specs/`` (or its ``subfolder``, e.g.
    ``hpo``)."""
    folder = shipped_spec_folder(subfolder)
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_spec(spec: str | Path | Spec) -> Spec:
    """Load a spec from a path, or by name from the package's ``specs/`` directory."""
    if isinstance(spec, Spec):
        return spec
    path = Path(spec)
    if path.is_file():
        return parse_spec(path.read_text(), source=str(path))
    if isinstance(spec, str) and "/" not in spec and not spec.endswith(".toml"):
        shipped = shipped_spec_folder() / f"{spec}.toml"
        if shipped.is_file():
            return parse_spec(shipped.read_text(), source=f"{spec}.toml")
    raise SpecError(
        f"no spec file {str(spec)!r} and no shipped spec of that name "
        f"(shipped: {', '.join(available_specs()) or 'none'})"
    )
