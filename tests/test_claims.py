"""The claims ledger: our IQM and stratified bootstrap against rliable's, verdicts, reproduce."""

import json

import numpy as np
import pytest

from myomorph.experiments.claims import CLAIMS, Claim, Group, claims_table, evaluate, group_stats, verdict
from myomorph.experiments.spec import parse_spec
from myomorph.report.stats import iqm, stratified_bootstrap_ci


def test_iqm_and_stratified_bootstrap_agree_with_rliable():
    rliable = pytest.importorskip("rliable")  # noqa: F841  (pip install rliable)
    from rliable import library, metrics

    rng = np.random.default_rng(7)
    scores = rng.gamma(2.0, 1.0, size=(10, 3)) * np.array([1.0, 5.0, 20.0])  # runs x tasks (strata)
    ours = iqm(scores.ravel())
    assert ours == pytest.approx(metrics.aggregate_iqm(scores), rel=1e-12)
    point, interval = library.get_interval_estimates(
        {"x": scores}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=20000, random_state=np.random.RandomState(0)
    )
    assert point["x"][0] == pytest.approx(ours, rel=1e-12)
    lo, hi = stratified_bootstrap_ci([scores[:, j] for j in range(3)], reps=20000)
    width = interval["x"][1, 0] - interval["x"][0, 0]
    # two Monte-Carlo estimates of the same percentiles: they agree to a small part of the width
    assert lo == pytest.approx(interval["x"][0, 0], abs=0.03 * width)
    assert hi == pytest.approx(interval["x"][1, 0], abs=0.03 * width)
    # stratification matters here: resampling the pooled runs gives a clearly wider interval
    lo_flat, hi_flat = stratified_bootstrap_ci(scores.ravel(), reps=20000)
    assert hi_flat - lo_flat > 1.2 * (hi - lo)


def _g(values):
    return group_stats("g", [np.asarray(values, dtype=float)])


def test_verdicts_follow_the_intervals():
    low, high = _g([1.0, 1.1, 0.9, 1.05]), _g([3.0, 3.2, 2.9, 3.1])
    overlap = _g([0.8, 3.5, 1.5, 2.9])
    assert verdict("less", low, [high]) == "reproduced"
    assert verdict("less", high, [low]) == "not reproduced"
    assert verdict("less", low, [overlap]).startswith("inconclusive")
    assert verdict("less", high, [low], higher_is_better=True) == "reproduced"
    assert verdict("not_worse", low, [overlap]) == "reproduced"
    assert verdict("not_worse", high, [low]) == "not reproduced"
    assert verdict("worst", high, [low, _g([1.2, 1.3, 1.1, 1.0])]) == "reproduced"
    assert verdict("worst", low, [high]) == "not reproduced"
    assert verdict("less", _g([1.0]), [high]) == "inconclusive (n = 1)"
    assert verdict("at_most_zero", _g([-1.0, 0.0]), [_g([-3.0])]) == "reproduced"
    assert verdict("at_most_zero", _g([-1.0, 0.5]), [_g([-3.0])]) == "not reproduced"
    assert verdict("below_zero", _g([-1.0, -2.0, -1.5]), [_g([-3.0, -2.5])]) == "reproduced"
    assert verdict("below_zero", _g([1.0, 2.0, 1.5]), [_g([-3.0, -2.5])]) == "not reproduced"


def test_claims_are_well_formed():
    with pytest.raises(ValueError, match="kind"):
        Claim("x", "fig3_oc", "bigger", {}, ({},))
    from myomorph.experiments.spec import available_specs, load_spec

    for c in CLAIMS:
        assert c.spec in available_specs()
        axes = set(load_spec(c.spec).grid)
        for filt in (c.a, *c.b, c.where):
            assert set(filt) <= axes, (c.claim, filt)
        assert c.across is None or c.across in axes


def _fake_sweep(root, name, runs):
    """A sweep directory with finished runs: (cell, seed, result) each."""
    sweep = root / name
    sweep.mkdir(parents=True)
    entries = []
    for i, (cell, seed, result) in enumerate(runs):
        rid = f"r{i}"
        (sweep / rid).mkdir()
        (sweep / rid / "config.json").write_text(
            json.dumps({"run_id": rid, "cell": cell, "seed": seed, "config": cell, "learner": "x", "spec": name})
        )
        (sweep / rid / "result.json").write_text(json.dumps(result))
        entries.append({"run_id": rid, "cell": cell, "seed": seed, "status": "done", "error": None})
    (sweep / "sweep.json").write_text(
        json.dumps(
            {"name": name, "spec": name, "learner": "x", "axes": list(runs[0][0]), "runs": entries, "report": {}}
        )
    )
    return sweep


def test_evaluate_spread_claim_on_a_sweep(tmp_path):
    runs = []
    for seed in (1, 2, 3, 4):
        for c in (0.05, 0.3):
            runs.append(({"morphology": "muscle", "c": c}, seed, {"best_cost": 10.0 + 0.1 * c + 0.01 * seed}))
            runs.append(({"morphology": "torque", "c": c}, seed, {"best_cost": 10.0 + 20.0 * c + 0.01 * seed}))
    sweep = _fake_sweep(tmp_path, "study", runs)
    claim = Claim(
        "muscle varies less across c",
        "study",
        "spread_less",
        {"morphology": "muscle"},
        ({"morphology": "torque"},),
        across="c",
    )
    res = evaluate(claim, sweep, "quick")
    assert res.verdict == "reproduced"
    muscle = res.groups[0]
    assert muscle.n == 4 and muscle.iqm == pytest.approx(0.5 * 0.1 * 0.25, rel=1e-9)  # std of 2 values
    less = Claim(
        "muscle lower", "study", "less", {"morphology": "muscle"}, ({"morphology": "torque"},), where={"c": 0.3}
    )
    assert evaluate(less, sweep, "quick").verdict == "reproduced"
    assert evaluate(less, tmp_path / "missing", "quick").verdict == "not run"
    rl = Claim("rl", "study", "less", {"morphology": "muscle"}, ({"morphology": "torque"},), rl=True)
    assert evaluate(rl, sweep, "quick").verdict == "inconclusive (budget)"
    table = claims_table([res])
    assert "reproduced" in table[-1] and "IQM" in table[-1]


def test_budget_tables_in_specs():
    text = """
name = "b"
learner = "toy-cmaes"
seeds = [1, 2, 3]
[base]
generations = 30
[grid]
function = ["sphere"]
[quick]
generations = 2
seeds = [1]
[medium]
generations = 10
[paper]
seeds = [1, 2, 3, 4]
"""
    spec = parse_spec(text)
    assert [r.config["generations"] for r in spec.expand(budget="medium")] == [10] * 3
    assert len(spec.expand(quick=True)) == 1 and spec.expand(quick=True) == spec.expand(budget="quick")
    assert len(spec.expand(budget="paper")) == 4 and len(spec.expand()) == 4
    assert spec.sweep_name(budget="medium") == "b-medium" and spec.sweep_name() == "b"
    with pytest.raises(ValueError, match="budget"):
        spec.expand(budget="huge")
    with pytest.raises(ValueError, match="budget"):
        spec.expand(quick=True, budget="medium")


def test_group_text_names_the_numbers():
    g = _g([1.0, 2.0, 3.0, 4.0])
    assert isinstance(g, Group) and "n = 4" in g.text() and "IQM 2.5" in g.text()
