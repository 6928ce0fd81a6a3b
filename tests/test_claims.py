"""The claims ledger: our IQM and stratified bootstrap against rliable's, verdicts, reproduce."""

import dataclasses
import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from myomorph.experiments import reproduce as reproduce_mod
from myomorph.experiments.claims import (
    BIPED_CLAIMS,
    CLAIMS,
    Claim,
    Group,
    claims_table,
    evaluate,
    group_stats,
    run_score,
    top_runs,
    top_runs_p,
    verdict,
)
from myomorph.experiments.spec import load_spec, parse_spec
from myomorph.report.load import load_sweep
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
    assert verdict("best", low, [high, _g([1.2, 1.3, 1.4, 1.5])]) == "reproduced"
    assert verdict("best", high, [low]) == "not reproduced"
    assert verdict("best", low, [high, overlap]).startswith("inconclusive")
    assert verdict("best", high, [low, _g([1.2, 1.3, 1.4, 1.5])], higher_is_better=True) == "reproduced"
    assert verdict("less", _g([1.0]), [high]) == "inconclusive (n = 1)"
    assert verdict("at_most_zero", _g([-1.0, 0.0]), [_g([-3.0])]) == "reproduced"
    assert verdict("at_most_zero", _g([-1.0, 0.5]), [_g([-3.0])]) == "not reproduced"
    assert verdict("below_zero", _g([-1.0, -2.0, -1.5]), [_g([-3.0, -2.5])]) == "reproduced"
    assert verdict("below_zero", _g([1.0, 2.0, 1.5]), [_g([-3.0, -2.5])]) == "not reproduced"


def test_claims_are_well_formed():
    with pytest.raises(ValueError, match="kind"):
        Claim("x", "fig3_oc", "bigger", {}, ({},))
    with pytest.raises(ValueError, match="score"):
        Claim("x", "fig3_oc", "less", {}, ({},), score="median")
    with pytest.raises(ValueError, match="over"):
        Claim("x", "fig3_oc", "less", {}, ({},), score="area")
    with pytest.raises(ValueError, match="b_sweep"):
        Claim("x", "fig3_oc", "less", {}, ({},), b_sweep="torque")
    with pytest.raises(ValueError, match="late"):
        Claim("x", "fig3_oc", "less", {}, ({},), late=0.0)
    from myomorph.experiments.spec import available_specs, load_spec

    for c in CLAIMS:
        assert c.spec in available_specs()
        axes = set(load_spec(c.spec).grid)
        other = c.b_sweep.format(suffix="") if c.b_sweep and "{sweep}" not in c.b_sweep else None
        b_axes = set(load_spec(other).grid) if other else axes  # B from another spec's sweep
        for filt, of in ((c.a, axes), *((f, b_axes) for f in c.b), (c.where, axes)):
            assert set(filt) <= of, (c.claim, filt)
        assert c.across is None or c.across in axes


def _fake_sweep(root, name, runs, metrics=None, config=None):
    """A sweep directory with finished runs: (cell, seed, result) each; ``metrics[i]`` (a dict of
    equal-length columns) becomes run i's metrics.csv, ``config(cell)`` its config (default the
    cell)."""
    sweep = root / name
    sweep.mkdir(parents=True)
    entries = []
    for i, (cell, seed, result) in enumerate(runs):
        rid = f"r{i}"
        (sweep / rid).mkdir()
        (sweep / rid / "config.json").write_text(
            json.dumps(
                {
                    "run_id": rid,
                    "cell": cell,
                    "seed": seed,
                    "config": config(cell) if config else cell,
                    "learner": "x",
                    "spec": name,
                }
            )
        )
        if metrics is not None:
            cols = metrics[i]
            rows = [",".join(cols)] + [",".join(repr(float(v)) for v in row) for row in zip(*cols.values())]
            (sweep / rid / "metrics.csv").write_text("\n".join(rows) + "\n")
        if result is not None:
            (sweep / rid / "result.json").write_text(json.dumps(result))
        status = "done" if result is not None else "pending"
        entries.append({"run_id": rid, "cell": cell, "seed": seed, "status": status, "error": None})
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


# --- the hopping rows (issue 10) ---------------------------------------------------------------

BIPED = {c.spec: c for c in BIPED_CLAIMS if c.kind != "less" or c.score != "final"}  # the three new rows


def test_top_runs_p_is_the_exchangeable_chance_of_the_top_k(tmp_path):
    # by hand: C(8, 4) / C(16, 4) = 70 / 1820; C(8, 3) / C(16, 3) = 56 / 560; 1 of 1 vs 1: 1 / 2
    assert top_runs_p(8, 8, 4) == pytest.approx(70 / 1820, rel=1e-12)
    assert top_runs_p(8, 8, 3) == pytest.approx(0.1, rel=1e-12)
    assert top_runs_p(1, 1, 1) == 0.5 and top_runs_p(5, 3, 0) == 1.0
    # a second implementation: every labelling of 4 A and 5 B runs among 9 ranked places
    for k in range(5):
        hits = sum(all(i in a for i in range(k)) for a in itertools.combinations(range(9), 4))
        assert top_runs_p(4, 5, k) == pytest.approx(hits / math.comb(9, 4), rel=1e-12)
    with pytest.raises(ValueError, match="k must be"):
        top_runs_p(2, 2, 3)
    assert top_runs([5.0, 1.0, 4.0], [3.0, 2.0], higher_is_better=True) == (2, pytest.approx(3 / 10))
    assert top_runs([5.0, 1.0, 4.0], [3.0, 2.0])[0] == 1  # lower is better: only 1.0 beats 2.0


def test_some_better_verdicts():
    muscle = _g([10.0, 11, 12, 13, 14, 15, 16, 17])
    four_above = _g([1.0, 2, 3, 4, 20, 21, 22, 23])  # 4 of 8 above every muscle run: p = 0.038
    three_above = _g([1.0, 2, 3, 4, 5, 21, 22, 23])  # p = 0.10
    assert verdict("some_better", four_above, [muscle], higher_is_better=True) == "reproduced"
    assert verdict("some_better", three_above, [muscle], higher_is_better=True).startswith("inconclusive")
    # the other way round: muscle's 4 best beat every torque run
    low = _g([1.0, 2, 3, 4, 5, 6, 7, 8])
    assert verdict("some_better", low, [_g([0.0, 0, 0, 0, 9, 10, 11, 12])], True) == "not reproduced"
    assert verdict("some_better", _g([100.0]), [_g([1.0])], True) == "inconclusive (n = 1)"
    # 3 seeds each can never be significant, even when every A run beats every B run
    assert verdict("some_better", _g([7.0, 8, 9]), [_g([1.0, 2, 3])], True).startswith("inconclusive")


def _curve(best_late, final, steps=10):
    """A test-return column over ``steps`` epochs of 1000 steps: rising, ``best_late`` at the
    second-to-last epoch (inside the last tenth: steps >= 9000), ``final`` at the end."""
    values = list(np.linspace(0.0, 5.0, steps - 2)) + [best_late, final]
    return {"step": [1000.0 * (i + 1) for i in range(steps)], "test_return_mean": values}


def test_late_best_claim_on_a_sweep(tmp_path):
    claim = BIPED["fig3_rl_hopping"]
    assert claim.kind == "some_better" and claim.score == "late_best"
    late = {"torque": [30.0, 31.0, 32.0, 33.0, 1.0, 2.0], "muscle": [10.0, 11.0, 12.0, 13.0, 14.0, 15.0]}
    runs, metrics = [], []
    for morph, bests in late.items():
        for seed, best in enumerate(bests, start=1):
            # the torque runs fall back at the very end: only their late best beats the muscle runs
            final = best - 25.0 if morph == "torque" else best
            runs.append(({"morphology": morph}, seed, {"test_return_mean": final}))
            metrics.append(_curve(best, final))
    sweep = _fake_sweep(tmp_path, "fig3_rl_hopping-quick", runs, metrics)
    res = evaluate(claim, sweep, "quick")
    torque, muscle = res.groups
    assert sorted(torque.scores) == sorted(late["torque"]) and sorted(muscle.scores) == sorted(late["muscle"])
    # 4 of 6 torque runs above the best muscle run (15): C(6, 4) / C(12, 4) = 15 / 495
    assert "4 of 6 torque runs" in res.note and f"p = {15 / 495:.3g}" in res.note
    assert res.verdict == "reproduced"
    # scored by the final value instead, every muscle run beats the best torque run (8):
    # C(6, 6) / C(12, 6) = 1 / 924, the claim's reverse
    final = dataclasses.replace(claim, score="final")
    assert evaluate(final, sweep, "quick").verdict == "not reproduced"
    # the window: run 0's column is 0 ... 5 over 8 epochs, then 30 and 5 (steps 9000, 10000)
    run0 = load_sweep(sweep).runs[0]
    assert run_score(run0, claim) == 30.0
    assert run_score(run0, dataclasses.replace(claim, higher_is_better=False)) == 5.0  # min over the last tenth
    assert run_score(run0, dataclasses.replace(claim, higher_is_better=False, late=1.0)) == 0.0  # over all rows


def _forces_sweep(root, relative):
    """fig10-style runs: morphology -> list of relative-return curves over sigmas 0, 100, 400."""
    runs = []
    for morph, curves in relative.items():
        for seed, curve in enumerate(curves, start=1):
            result = {"test_return_mean": 100.0, "forces_relative": curve, "forces_sigmas": [0.0, 100.0, 400.0]}
            runs.append(({"morphology": morph}, seed, result))
    return _fake_sweep(root, "fig10_hopping_forces-quick", runs)


def test_forces_claim_scores_the_mean_relative_return(tmp_path):
    claim = BIPED["fig10_hopping_forces"]
    # by hand: trapezoid over sigma 0-100-400 / 400 = (0.5 (1 + 0.9) 100 + 0.5 (0.9 + 0.5) 300) / 400
    area = (95.0 + 210.0) / 400.0
    muscle = [[1.0, 0.99, 0.95 - 0.01 * i] for i in range(4)]
    torque = [[1.0, 0.9, 0.5 + 0.01 * i] for i in range(4)]
    res = evaluate(claim, _forces_sweep(tmp_path / "a", {"muscle": muscle, "torque": torque}), "quick")
    assert res.groups[1].scores[0] == pytest.approx(area, rel=1e-12)
    assert res.verdict == "reproduced"
    res = evaluate(claim, _forces_sweep(tmp_path / "b", {"muscle": torque, "torque": muscle}), "quick")
    assert res.verdict == "not reproduced"
    mixed = {"muscle": [muscle[0], torque[0], muscle[1]], "torque": [torque[1], muscle[2], torque[2]]}
    assert evaluate(claim, _forces_sweep(tmp_path / "c", mixed), "quick").verdict == "inconclusive (CIs overlap)"
    one = {"muscle": muscle[:1], "torque": torque[:1]}
    assert evaluate(claim, _forces_sweep(tmp_path / "d", one), "quick").verdict == "inconclusive (n = 1)"
    assert "forces_sigmas" in claims_table([res])[-1]


def _fmax_sweeps(root, muscle, torque):
    """The muscle sweep over F_max and the generated torque sweep over tau_max next to it:
    ``muscle[seed] = [final return at each F_max]``, the same for torque."""

    def cells(axis, values, finals):
        return [
            ({"env_kwargs": {"morphology_kwargs": {axis: v}}}, seed, {"test_return_mean": r})
            for seed, returns in finals.items()
            for v, r in zip(values, returns)
        ]

    m = _fake_sweep(root, "fig12_hopping_fmax-quick", cells("f_max", [2000.0, 5000.0], muscle))
    if torque is not None:
        _fake_sweep(root, "fig12_hopping_fmax-quick_torque", cells("tau_max", [[50.0] * 7, [90.0] * 7], torque))
    return m


def test_fmax_claim_compares_the_muscle_sweep_with_the_generated_torque_sweep(tmp_path):
    claim = BIPED["fig12_hopping_fmax"]
    steady = {s: [100.0 + s, 104.0 + s] for s in (1, 2, 3)}  # std across F_max: 2
    varied = {s: [50.0, 90.0 + s] for s in (1, 2, 3)}  # std across tau_max: 20 + s / 2
    res = evaluate(claim, _fmax_sweeps(tmp_path / "a", steady, varied), "quick")
    muscle, torque = res.groups
    assert muscle.label.startswith("fig12_hopping_fmax-quick ") and torque.label.startswith(
        "fig12_hopping_fmax-quick_torque"
    )
    assert muscle.scores == pytest.approx([2.0] * 3) and sorted(torque.scores) == pytest.approx([20.5, 21.0, 21.5])
    assert res.verdict == "reproduced"
    assert evaluate(claim, _fmax_sweeps(tmp_path / "b", varied, steady), "quick").verdict == "not reproduced"
    one = evaluate(claim, _fmax_sweeps(tmp_path / "c", {1: steady[1]}, {1: varied[1]}), "quick")
    assert one.verdict == "inconclusive (n = 1)"
    missing = evaluate(claim, _fmax_sweeps(tmp_path / "d", steady, None), "quick")
    assert missing.verdict == "not run" and "fig12_hopping_fmax-quick_torque" in missing.note


JOINTS = ("lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")


def _muscle_fmax_sweep(root, done=True):
    """A finished (or not) quick fig12 muscle sweep with peak_torques.json in every finished run."""

    def config(cell):
        return {"task": "BipedHop", "morphology": "muscle", "steps": 6000, "peak_episodes": 2, **cell}

    runs = [
        (
            {"env_kwargs": {"morphology_kwargs": {"f_max": f}}},
            1,
            {"test_return_mean": 50.0} if done or f < 3000 else None,
        )
        for f in (2000.0, 5000.0)
    ]
    sweep = _fake_sweep(root, "fig12_hopping_fmax-quick", runs, config=config)
    for i, f in enumerate((2000.0, 5000.0)):
        if runs[i][2] is not None:
            peaks = dict(zip(JOINTS, [f / 100.0 * (j + 1) for j in range(7)]))
            (sweep / f"r{i}" / "peak_torques.json").write_text(json.dumps({"peak_torques": peaks}))
    return sweep


def test_reproduce_generates_and_runs_the_fmax_torque_sweep(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(reproduce_mod, "run_spec", lambda spec, out, **kw: calls.append((spec, out, kw)) or "ran")
    sweep = _muscle_fmax_sweep(tmp_path)
    status = reproduce_mod.run_follow_ups("fig12_hopping_fmax", sweep, tmp_path)
    assert status == {"fig12_hopping_fmax-quick_torque": "ran"}
    ((path, out, kw),) = calls
    spec = load_spec(path)
    assert out == tmp_path and kw["budget"] == "paper"  # run as written: the muscle sweep's own budget
    assert spec.sweep_name(budget="paper") == "fig12_hopping_fmax-quick_torque"
    # the claim reads the sweep the follow-up writes
    claim = BIPED["fig12_hopping_fmax"]
    (follow,) = [f for f in reproduce_mod.FOLLOW_UPS if f.spec == claim.spec]
    assert claim.b_sweep == follow.sweep
    # tau_max of the 5000 N cell: the peaks written above (legs share the larger: equal here x j)
    taus = sorted(r.config["env_kwargs"]["morphology_kwargs"]["tau_max"][0] for r in spec.expand())
    assert taus == [20.0, 50.0] and all(r.config["morphology"] == "torque" for r in spec.expand())
    # an unfinished muscle sweep generates nothing
    calls.clear()
    unfinished = _muscle_fmax_sweep(tmp_path / "u", done=False)
    status = reproduce_mod.run_follow_ups("fig12_hopping_fmax", unfinished, tmp_path / "u")
    assert calls == [] and "not generated" in status["fig12_hopping_fmax-quick_torque"]
    assert reproduce_mod.run_follow_ups("fig3_oc", sweep, tmp_path) == {}


def test_reproduce_publishes_the_page_with_small_copies_of_its_figures(tmp_path):
    from PIL import Image

    from myomorph.experiments.claims import Claim

    claim = Claim(
        claim="Toy: the sphere is easier than Rosenbrock",
        spec="toy",
        metric="best_cost",
        kind="less",
        a={"function": "sphere"},
        b=({"function": "rosenbrock"},),
    )
    out, docs = tmp_path / "out", tmp_path / "docs"
    (docs / "results").mkdir(parents=True)
    (docs / "results" / "stale_figure.png").write_bytes(b"")  # an earlier page's: removed
    page = reproduce_mod.reproduce(
        out, "quick", specs=["toy"], backend="serial", claims=(claim,), publish=docs, preface="Made in a test."
    )
    published = (docs / "results.md").read_text()
    assert "Made in a test." in published and "Toy: the sphere" in published
    links = re.findall(r"\]\(([^)]+)\)", published)
    assert links and all(link.startswith("results/toy_") for link in links)
    for link in links:  # every link of the published page resolves, to a small PNG
        with Image.open(docs / link) as img:
            assert img.width <= reproduce_mod.PUBLISHED_WIDTH
    assert set(Path(link).name for link in links) == {p.name for p in (docs / "results").glob("*.png")}
    # the output root's page still links the sweep's own report and full-size figures
    own = page.read_text()
    assert "toy-quick/report/report.md" in own
    # each study's line names the code its finished runs were computed with
    assert re.search(r"\[toy\]\([^)]*\): [^;]*; code: ([0-9a-f]{7}(\+modified)?|unknown) \(\d+\)", own)
    assert own.split("## Claims")[1] != published.split("## Claims")[1]
    # --report-only reads how far each sweep is from its run directories
    runs = sorted((out / "toy-quick").glob("*/result.json"))
    runs[0].unlink()
    again = reproduce_mod.reproduce(out, "quick", specs=["toy"], claims=(claim,), run=False).read_text()
    n = len(runs)
    assert f"[toy](toy-quick/report/report.md): {n} runs: {n - 1} done, 1 partial" in again
    # a sweep without a finished run gets no figures (they would show unfinished runs only)
    for result in runs[1:]:
        result.unlink()
    none = reproduce_mod.reproduce(out, "quick", specs=["toy"], claims=(claim,), run=False).read_text()
    assert "Not reported (no finished run): toy" in none and "toy-quick/report" not in none


def test_an_rl_row_names_the_groups_that_solved_the_task(tmp_path):
    """One group solving is not enough for a verdict: the row stays "inconclusive (budget)"
    and says which group got its hand within 2 cm, and the updates of each run."""
    runs, metrics = [], []
    for seed in (1, 2):
        for morph, final in (("muscle", 0.10), ("torque", 0.011)):
            runs.append(({"morphology": morph}, seed, {"test_return_mean": -1500.0 - 100 * final + seed}))
            metrics.append({"updates": [30.0, 60.0], "test_final_distance_mean": [0.5, final]})
    sweep = _fake_sweep(tmp_path, "rl", runs, metrics=metrics)
    claim = Claim(
        "rl",
        "rl",
        "less",
        {"morphology": "muscle"},
        ({"morphology": "torque"},),
        metric="test_return_mean",
        higher_is_better=True,
        rl=True,
    )
    res = evaluate(claim, sweep, "medium")
    assert res.verdict == "inconclusive (budget)"
    assert "< 2 cm): muscle no, torque yes; updates per run: 60, 60, 60, 60" in res.note
    for m in metrics:
        m["test_final_distance_mean"][-1] = 0.015
    solved = _fake_sweep(tmp_path / "b", "rl", runs, metrics=metrics)
    res = evaluate(claim, solved, "medium")
    assert res.verdict != "inconclusive (budget)" and "muscle yes, torque yes" in res.note


def test_b_groups_from_another_specs_sweep_at_the_same_budget(tmp_path):
    """The PD gain-range rows compare pd_gain_ranges' runs with fig4_pd_oc's torque runs of the
    same budget (b_sweep "fig4_pd_oc{suffix}")."""
    ranges = [r for r in CLAIMS if r.spec == "pd_gain_ranges"]
    assert len(ranges) == 3
    kwargs = ranges[2].a["morphology_kwargs"]
    cells = [({"morphology_kwargs": kwargs}, s, {"best_cost": 160.0 + s}) for s in (1, 2, 3)]
    _fake_sweep(tmp_path, "pd_gain_ranges-medium", cells)
    torque = [({"morphology": m}, s, {"best_cost": c + s}) for s in (1, 2, 3) for m, c in (("torque", 170.0),)]
    res = evaluate(ranges[2], tmp_path / "pd_gain_ranges-medium", "medium")
    assert res.verdict == "not run" and "fig4_pd_oc-medium" in res.note
    _fake_sweep(tmp_path, "fig4_pd_oc-medium", torque + [({"morphology": "muscle"}, 1, {"best_cost": 1.0})])
    res = evaluate(ranges[2], tmp_path / "pd_gain_ranges-medium", "medium")
    assert [g.n for g in res.groups] == [3, 3] and res.verdict == "reproduced"


def test_provenance_counts_the_code_of_the_finished_runs(tmp_path):
    def run(name, versions, done=True):
        d = tmp_path / name
        d.mkdir()
        (d / "versions.json").write_text(json.dumps(versions))
        if done:
            (d / "result.json").write_text("{}")

    run("a", {"myomorph_git": "a" * 40, "myomorph_git_dirty": False})
    run("b", {"myomorph_git": "a" * 40, "myomorph_git_dirty": False})
    run("c", {"myomorph_git": "b" * 40, "myomorph_git_dirty": True})
    run("d", {"python": "3.11"})  # not in a git checkout
    run("e", {"myomorph_git": "c" * 40}, done=False)  # unfinished: not counted
    assert reproduce_mod.provenance(tmp_path) == "code: aaaaaaa (2), bbbbbbb+modified (1), unknown (1)"
    assert reproduce_mod.provenance(tmp_path / "a") == ""


def test_a_claim_reads_a_path_into_the_result_and_subtracts_a_baseline(tmp_path):
    """Fig. 8's rows read the fixed-goal evaluation (result.json's robustness table), not the
    training's test return, and the second one the return lost under the load."""

    def result(nominal, loaded, trained=-1500.0):
        table = {"none": {"return_mean": nominal}, "chaotic 2.14 kg": {"return_mean": loaded}}
        return {"test_return_mean": trained, "robustness": table}

    runs = []
    for seed in (1, 2, 3):
        # torque: higher nominal return and higher return under the load, but it loses more
        runs.append(({"morphology": "muscle"}, seed, result(-1600.0 - seed, -1650.0 - seed)))
        runs.append(({"morphology": "torque"}, seed, result(-1500.0 - seed, -1620.0 - 2 * seed)))
    runs.append(({"morphology": "torque"}, 4, {"test_return_mean": -1.0}))  # no evaluation: no score
    sweep = _fake_sweep(tmp_path, "fig8", runs)
    by_name = {c.claim: c for c in CLAIMS if c.spec == "fig8_robustness"}
    loaded, lost = (dataclasses.replace(c, spec="fig8", rl=False) for c in by_name.values())
    assert loaded.minus is None and lost.minus == "robustness/none/return_mean"
    res = evaluate(loaded, sweep, "quick")
    assert [g.n for g in res.groups] == [3, 3] and res.verdict == "not reproduced"
    assert res.groups[0].iqm == pytest.approx(-1652.0)
    res = evaluate(lost, sweep, "quick")
    assert res.verdict == "reproduced"
    assert res.groups[0].iqm == pytest.approx(-50.0) and res.groups[1].iqm == pytest.approx(-122.0)
    assert (
        "robustness/chaotic 2.14 kg/return_mean - robustness/none/return_mean, higher is better"
        in (claims_table([res])[-1])
    )
    with pytest.raises(ValueError, match="minus"):
        Claim("x", "fig8", "less", {}, ({},), minus="a/b", score="late_best")


def test_the_robustness_claims_name_conditions_their_spec_evaluates():
    from myomorph.experiments.spec import load_spec
    from myomorph.rl.robustness import condition_name

    for c in (c for c in CLAIMS if "robustness/" in c.metric + (c.minus or "")):
        specs = [c.spec] + ([c.b_sweep.format(suffix="")] if c.b_sweep else [])
        for budget, spec in itertools.product(("quick", "medium", "paper"), specs):
            for run in load_spec(spec).expand(budget=budget):
                names = {condition_name(None)} | {condition_name(load) for load in run.config["robustness"]}
                for path in (c.metric, c.minus):
                    if path and path.startswith("robustness/"):
                        assert path.split("/")[1] in names, (c.claim, budget, names)


def test_curve_mean_scores_the_area_under_the_learning_curve(tmp_path):
    """Two groups end at the same return; the one that got there earlier is the more
    data-efficient (score curve_mean: trapezoid area over the steps / step range)."""
    steps = [0.0, 1.0, 2.0, 4.0]
    early, late = [-10.0, -2.0, -1.0, -1.0], [-10.0, -9.0, -5.0, -1.0]
    runs, metrics = [], []
    for seed in (1, 2, 3):
        runs.append(({"morphology": "muscle"}, seed, {"test_return_mean": -1.0}))
        metrics.append({"step": steps, "test_return_mean": [v - 0.01 * seed for v in early]})
        runs.append(({"morphology": "torque"}, seed, {"test_return_mean": -1.0}))
        metrics.append({"step": steps, "test_return_mean": [v - 0.01 * seed for v in late]})
    sweep = _fake_sweep(tmp_path, "rl", runs, metrics)
    (claim,) = [c for c in CLAIMS if c.score == "curve_mean" and c.spec == "fig3_rl_reaching"]
    claim = dataclasses.replace(claim, spec="rl", where={}, rl=False)
    res = evaluate(claim, sweep, "quick")
    expected = (0.5 * (-10 - 2) + 0.5 * (-2 - 1) + 2 * (-1.0)) / 4 - 0.02  # seed 2, the IQM of 3
    assert res.groups[0].iqm == pytest.approx(expected) and res.verdict == "reproduced"
    final = dataclasses.replace(claim, score="final")
    assert evaluate(final, sweep, "quick").verdict.startswith("inconclusive")  # the same end
    assert "area under the learning curve" in claims_table([res])[-1]


def test_study_figures_are_drawn_where_their_files_are(tmp_path, monkeypatch):
    calls = []

    def draws(sweep):
        calls.append(sweep.name)
        return sweep / "report" / "x.png"

    def finds_nothing(sweep):
        raise FileNotFoundError("nothing here")

    def breaks(sweep):
        raise ValueError("bad data")

    import sys

    module = sys.modules[__name__]
    monkeypatch.setattr(module, "draws", draws, raising=False)
    monkeypatch.setattr(module, "finds_nothing", finds_nothing, raising=False)
    monkeypatch.setattr(module, "breaks", breaks, raising=False)
    monkeypatch.setattr(
        reproduce_mod,
        "STUDY_FIGURES",
        (
            ("a.npz", f"{__name__}:draws", "A"),
            ("a.npz", f"{__name__}:finds_nothing", "B"),
            ("b.npz", f"{__name__}:breaks", "C"),
        ),
    )
    for sweep, files in (("one", ["a.npz"]), ("two", ["a.npz", "b.npz"]), ("none", [])):
        (tmp_path / sweep / "run").mkdir(parents=True)
        for f in files:
            (tmp_path / sweep / "run" / f).write_bytes(b"")
    logged = []
    assert reproduce_mod.draw_study_figures(tmp_path / "one", logged.append) == [tmp_path / "one" / "report" / "x.png"]
    assert logged == []  # nothing to draw for B: left out quietly
    reproduce_mod.draw_study_figures(tmp_path / "two", logged.append)
    assert logged == ["no figure of the C (ValueError: bad data)"]
    assert reproduce_mod.draw_study_figures(tmp_path / "none", logged.append) == []
    assert calls == ["one", "two"]


def test_a_sweep_without_finished_runs_is_not_run(tmp_path):
    sweep = _fake_sweep(tmp_path, "rl", [({"morphology": "muscle"}, 1, None), ({"morphology": "torque"}, 1, None)])
    claim = Claim("x", "rl", "less", {"morphology": "muscle"}, ({"morphology": "torque"},), rl=True)
    res = evaluate(claim, sweep, "medium")
    assert res.verdict == "not run" and "no finished run in rl" in res.note


def test_a_b_group_of_another_sweep_is_named_and_judged_on_its_own_runs(tmp_path):
    """The 60 N m row compares torque at 30 N m (A, actuators_30nm) with torque at 60 N m (B,
    the actuators_60nm sweep): the B label names its sweep, and "solved" is each group's own:
    the 30 N m sweep's torque runs solving does not make the 60 N m group solved."""
    (claim,) = [c for c in CLAIMS if c.claim.startswith("Torque limit (RL")]

    def sweep(name, returns, final):
        runs = [({"morphology": "torque"}, s, {"test_return_mean": r}) for s, r in zip((1, 2, 3), returns)]
        metrics = [{"updates": [10.0, 20.0], "test_final_distance_mean": [0.5, final]} for _ in runs]
        _fake_sweep(tmp_path, name, runs, metrics=metrics)

    sweep("actuators_30nm-medium", [-1500.0, -1510.0, -1505.0], 0.01)
    sweep("actuators_60nm-medium", [-1900.0, -1950.0, -1925.0], 0.30)
    res = evaluate(claim, tmp_path / "actuators_30nm-medium", "medium")
    assert [g.label for g in res.groups] == ["torque", "torque (actuators_60nm-medium)"]
    assert res.verdict == "inconclusive (budget)" and "torque yes, torque (actuators_60nm-medium) no" in res.note
    (tmp_path / "actuators_60nm-medium").rename(tmp_path / "old")
    sweep("actuators_60nm-medium", [-1900.0, -1950.0, -1925.0], 0.015)
    assert evaluate(claim, tmp_path / "actuators_30nm-medium", "medium").verdict == "reproduced"
