"""Hyperparameter search with the cross-entropy method over truncated log-normals (paper C.3).

Each hyperparameter h has bounds [a, b] and a log-normal search distribution truncated to them,
initially log mu = (log a + log b) / 2 and log sigma = (log b - log a) / 4. Every iteration draws
``sets`` parameter sets, trains one run per set on the experiment runner (local pool or Ray,
finished runs skipped, interrupted ones resumed), scores each by a key of its ``result.json``,
and refits the distribution to the ``elite`` best sets by maximum likelihood (mean and standard
deviation of log h; sigma is kept above 1 % of the initial one so the search cannot collapse
onto one value). A failed run scores -inf and is never elite.

HPO specs are TOML::

    name = "fig6_hpo_muscle"
    learner = "mpo"
    seed = 1                      # the search's seed (sampling) and every run's seed
    score = "test_return_mean"    # the result.json key to rank by
    maximize = true
    [base]                        # learner config shared by every run
    env_id = "myomorph/ArmReachPrecise-muscle-v0"
    [space]                       # name = [low, high]; "table.key" tunes a key of a table
    "agent.lr_actor" = [2.5e-4, 3e-2]
    [cem]
    sets = 50
    elite = 10
    iterations = 7
    [quick]                       # overrides of [base] keys and of sets / elite / iterations
    sets = 4                      # ([medium] likewise; without a table a budget has no search)

``hpo.json`` in the search's directory records the search (``search``: name, score, CEM sizes,
base config), every iteration (distribution, sets, scores, run ids) and the best set; rerunning
the command continues the search.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import store
from .runner import run_spec
from .spec import Spec, SpecError, available_specs, check_budget, shipped_spec_folder

#: The budget tables an HPO spec may have; its top-level keys are the paper's budget.
BUDGET_TABLES = ("quick", "medium")
HPO_KEYS = ("name", "description", "learner", "seed", "score", "maximize", "base", "space", "cem", *BUDGET_TABLES)
CEM_KEYS = {"sets": 50, "elite": 10, "iterations": 7}


@dataclass
class LogNormalCEM:
    """The search distribution: one truncated log-normal per hyperparameter."""

    bounds: dict[str, tuple[float, float]]
    log_mu: dict[str, float] = field(default_factory=dict)
    log_sigma: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, (lo, hi) in self.bounds.items():
            if not 0 < lo < hi:
                raise ValueError(f"hpo: bounds of {name!r} must satisfy 0 < low < high, got [{lo}, {hi}]")
            self.log_mu.setdefault(name, 0.5 * (math.log(lo) + math.log(hi)))
            self.log_sigma.setdefault(name, 0.25 * (math.log(hi) - math.log(lo)))

    def sample(self, n: int, rng: np.random.Generator) -> list[dict[str, float]]:
        """``n`` parameter sets, each value inside its bounds (rejection in log space)."""
        columns = {}
        for name, (lo, hi) in self.bounds.items():
            lo_, hi_ = math.log(lo), math.log(hi)
            out = np.empty(0)
            for _ in range(1000):
                draw = rng.normal(self.log_mu[name], self.log_sigma[name], size=4 * n)
                out = np.concatenate([out, draw[(draw >= lo_) & (draw <= hi_)]])
                if out.size >= n:
                    break
            else:  # the distribution sits far outside the bounds: fall back to clipping
                out = np.clip(rng.normal(self.log_mu[name], self.log_sigma[name], size=n), lo_, hi_)
            columns[name] = np.exp(out[:n])
        return [{name: float(columns[name][i]) for name in self.bounds} for i in range(n)]

    def refit(self, sets: list[dict[str, float]], scores: list[float], elite: int) -> None:
        """Maximum-likelihood log-normal fit to the ``elite`` best-scoring sets."""
        order = np.argsort(-np.asarray(scores, dtype=float), kind="stable")[:elite]
        for name, (lo, hi) in self.bounds.items():
            logs = np.log([sets[i][name] for i in order])
            floor = 0.01 * 0.25 * (math.log(hi) - math.log(lo))
            self.log_mu[name] = float(logs.mean())
            self.log_sigma[name] = max(float(logs.std()), floor)

    def state(self) -> dict[str, Any]:
        return {"log_mu": dict(self.log_mu), "log_sigma": dict(self.log_sigma)}


@dataclass(frozen=True)
class HPOSpec:
    """A validated HPO spec (see the module docstring)."""

    name: str
    learner: str
    seed: int
    score: str
    maximize: bool
    base: dict
    space: dict[str, tuple[float, float]]
    sets: int
    elite: int
    iterations: int
    description: str = ""
    budgets: tuple[str, ...] = ("paper",)

    @property
    def trainings(self) -> int:
        """The runs a whole search trains: sets x iterations."""
        return self.sets * self.iterations


def parse_hpo(text: str, source: str = "<hpo>", quick: bool = False, budget: str | None = None) -> HPOSpec:
    """Parse an HPO spec at ``budget`` (``quick``, ``medium`` or ``paper``; ``quick=True`` is
    ``budget="quick"``), applying that budget's table; errors name the key. ``budgets`` of the
    result lists the budgets the spec has (``paper`` and its tables)."""
    budget = check_budget(budget or ("quick" if quick else "paper"))
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: invalid TOML: {exc}") from exc
    for key in data:
        if key not in HPO_KEYS:
            raise SpecError(f"{source}: unknown key {key!r} (allowed: {', '.join(HPO_KEYS)})")
    for key in ("name", "learner", "score", "space"):
        if key not in data:
            raise SpecError(f"{source}: missing required key {key!r}")
    cem = {**CEM_KEYS, **data.get("cem", {})}
    base = dict(data.get("base", {}))
    for key in data.get("cem", {}):
        if key not in CEM_KEYS:
            raise SpecError(f"{source}: [cem].{key}: unknown key (allowed: {', '.join(CEM_KEYS)})")
    if budget != "paper":
        for key, value in data.get(budget, {}).items():
            (cem if key in CEM_KEYS else base)[key] = value
    space = {}
    for name, bounds in data["space"].items():
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(isinstance(b, (int, float)) for b in bounds)):
            raise SpecError(f"{source}: [space].{name}: expected [low, high], got {bounds!r}")
        space[name] = (float(bounds[0]), float(bounds[1]))
    for key in ("sets", "elite", "iterations"):
        if not (isinstance(cem[key], int) and cem[key] >= 1):
            raise SpecError(f"{source}: [cem].{key}: expected a positive integer, got {cem[key]!r}")
    if cem["elite"] > cem["sets"]:
        raise SpecError(f"{source}: [cem].elite ({cem['elite']}) exceeds sets ({cem['sets']})")
    return HPOSpec(
        name=data["name"],
        learner=data["learner"],
        seed=int(data.get("seed", 1)),
        score=data["score"],
        maximize=bool(data.get("maximize", True)),
        base=base,
        space=space,
        sets=cem["sets"],
        elite=cem["elite"],
        iterations=cem["iterations"],
        description=data.get("description", ""),
        budgets=("paper", *(b for b in BUDGET_TABLES if b in data)),
    )


def _cell(base: dict, values: dict[str, float]) -> dict:
    """A run's config cell: dotted names go into (a copy of) the base's table."""
    cell: dict[str, Any] = {}
    for name, value in values.items():
        if "." in name:
            table, key = name.split(".", 1)
            cell.setdefault(table, dict(base.get(table, {})))[key] = value
        else:
            cell[name] = value
    return cell


def run_hpo(
    spec: HPOSpec,
    out: str | Path,
    backend: str = "process",
    workers: int | None = None,
    address: str | None = None,
    log=print,
) -> dict:
    """Run (or continue) a CEM search; returns the ``hpo.json`` record."""
    log = log or (lambda message: None)
    root = Path(out) / spec.name
    root.mkdir(parents=True, exist_ok=True)
    record_path = root / "hpo.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {"iterations": []}
    cem = LogNormalCEM(spec.space)
    done = [it for it in record["iterations"] if it.get("complete")]
    if done:
        last = done[-1]["distribution_after"]
        cem.log_mu.update(last["log_mu"])
        cem.log_sigma.update(last["log_sigma"])
    record["iterations"] = done
    # what the search is, for its figures (myomorph.report.hpo): not read back by the search
    record["search"] = {
        "name": spec.name,
        "learner": spec.learner,
        "score": spec.score,
        "maximize": spec.maximize,
        "seed": spec.seed,
        "sets": spec.sets,
        "elite": spec.elite,
        "iterations": spec.iterations,
        "base": spec.base,
    }
    store.atomic_write_bytes(record_path, json.dumps(record, indent=1).encode())
    base = {k: v for k, v in spec.base.items()}
    sign = 1.0 if spec.maximize else -1.0
    for k in range(len(done), spec.iterations):
        rng = np.random.default_rng(np.random.SeedSequence([spec.seed, k]))
        before = cem.state()
        sets = cem.sample(spec.sets, rng)
        sweep = Spec(
            name=f"iter{k:02d}",
            learner=spec.learner,
            seeds=(spec.seed,),
            base=base,
            cells=tuple(_cell(base, s) for s in sets),
            source=f"{spec.name} iteration {k}",
            text=f"# CEM iteration {k} of {spec.name}\n",
        )
        result = run_spec(sweep, root, backend=backend, workers=workers, address=address, log=log)
        scores, run_ids = [], []
        for status in result.runs:
            run_ids.append(status.run_id)
            value = float("-inf")
            result_file = status.dir / store.RESULT
            if status.status == "done" and result_file.exists():
                raw = json.loads(result_file.read_text()).get(spec.score)
                if isinstance(raw, (int, float)) and math.isfinite(raw):
                    value = sign * float(raw)
            scores.append(value)
        cem.refit(sets, scores, spec.elite)
        record["iterations"].append(
            {
                "iteration": k,
                "distribution_before": before,
                "sets": sets,
                "run_ids": run_ids,
                "scores": [s * sign if math.isfinite(s) else None for s in scores],
                "distribution_after": cem.state(),
                "complete": True,
            }
        )
        everything = [(s, p) for it in record["iterations"] for s, p in zip(it["scores"], it["sets"]) if s is not None]
        if everything:
            best_score, best_set = max(everything, key=lambda sp: sign * sp[0])
            record["best"] = {"score": best_score, "set": best_set}
        store.atomic_write_bytes(record_path, json.dumps(record, indent=1).encode())
        log(
            f"{spec.name}: iteration {k + 1}/{spec.iterations} done; best {spec.score} so far "
            f"{record.get('best', {}).get('score')}"
        )
    return record


def load_hpo(spec: str | Path, quick: bool = False, budget: str | None = None) -> HPOSpec:
    """An HPO spec from a path, or by name from the package's ``specs/hpo/`` directory, at
    ``budget`` (as :func:`parse_hpo`)."""
    path = Path(spec)
    if not path.is_file():
        shipped = shipped_spec_folder("hpo") / f"{spec}.toml"
        if not shipped.is_file():
            raise FileNotFoundError(
                f"no HPO spec {spec!r} (a file, or a name in specs/hpo/: {', '.join(available_searches())})"
            )
        return parse_hpo(shipped.read_text(), source=str(spec), quick=quick, budget=budget)
    return parse_hpo(path.read_text(), source=str(path), quick=quick, budget=budget)


def available_searches() -> list[str]:
    """Names of the HPO specs shipped in ``myomorph/experiments/specs/hpo/``."""
    return available_specs("hpo")


def search_at(spec: str | Path, budget: str) -> HPOSpec | None:
    """The search of HPO spec ``spec`` at ``budget``, named ``<name>-quick`` / ``<name>-medium``
    below the paper's budget (its directory under an output root), or None when the spec has
    no table for that budget."""
    searched = load_hpo(spec, budget=budget)
    if budget not in searched.budgets:
        return None
    if budget == "paper":
        return searched
    return HPOSpec(**{**searched.__dict__, "name": f"{searched.name}-{budget}"})


def add_cli(subparsers) -> None:
    """``myomorph hpo SPEC [--quick] [--backend ...] --out DIR``."""
    p = subparsers.add_parser("hpo", help="hyperparameter search (CEM over truncated log-normals)")
    p.add_argument("spec", help="an HPO spec file or the name of a shipped one")
    p.add_argument("--out", default="runs", help="output root (default: runs)")
    p.add_argument("--quick", action="store_true", help="apply the spec's [quick] overrides")
    p.add_argument("--backend", choices=["serial", "process", "ray"], default="process")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--address", default=None, help="Ray cluster address")

    def command(args) -> int:
        spec = search_at(args.spec, "quick" if args.quick else "paper")
        if spec is None:
            raise SpecError(f"{args.spec}: no [quick] table")
        record = run_hpo(spec, args.out, backend=args.backend, workers=args.workers, address=args.address)
        best = record.get("best")
        print(f"best {spec.score}: {best['score'] if best else None}  set: {best['set'] if best else None}")
        return 0 if best else 1

    p.set_defaults(func=command)
