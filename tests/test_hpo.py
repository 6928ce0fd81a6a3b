"""CEM hyperparameter search over truncated log-normals, on the runner with the toy learner."""

import json
import math
import re

import numpy as np
import pytest

from myomorph.experiments.hpo import LogNormalCEM, available_searches, load_hpo, parse_hpo, run_hpo, search_at
from myomorph.experiments.spec import SpecError

SPEC = """
name = "toy_hpo"
learner = "toy-cmaes"
seed = 3
score = "best_cost"
maximize = false
[base]
function = "sphere"
generations = 6
popsize = 6
[space]
sigma0 = [0.001, 3.0]
shift = [0.01, 2.0]
[cem]
sets = 6
elite = 2
iterations = 2
"""


def test_initial_distribution_and_truncation():
    cem = LogNormalCEM({"lr": (1e-4, 1e-2)})
    assert cem.log_mu["lr"] == pytest.approx(math.log(1e-3))
    assert cem.log_sigma["lr"] == pytest.approx(0.25 * math.log(100))
    samples = cem.sample(2000, np.random.default_rng(0))
    values = np.array([s["lr"] for s in samples])
    assert values.min() >= 1e-4 and values.max() <= 1e-2
    assert np.median(np.log(values)) == pytest.approx(math.log(1e-3), abs=0.1)
    # a normal truncated at +-2 sigma keeps sigma * sqrt(1 - 4 phi(2) / (Phi(2) - Phi(-2)))
    phi2 = math.exp(-2.0) / math.sqrt(2 * math.pi)
    mass = math.erf(2 / math.sqrt(2))
    assert np.std(np.log(values)) == pytest.approx(cem.log_sigma["lr"] * math.sqrt(1 - 4 * phi2 / mass), rel=0.05)


def test_refit_is_the_elites_maximum_likelihood_fit():
    cem = LogNormalCEM({"a": (1e-3, 1.0)})
    sets = [{"a": v} for v in (0.001, 0.01, 0.1, 0.5)]
    cem.refit(sets, scores=[1.0, 4.0, 3.0, 0.0], elite=2)
    logs = np.log([0.01, 0.1])
    assert cem.log_mu["a"] == pytest.approx(logs.mean())
    assert cem.log_sigma["a"] == pytest.approx(logs.std())


def test_search_runs_on_the_runner_and_continues(tmp_path):
    spec = parse_hpo(SPEC)
    one = run_hpo(parse_hpo(SPEC.replace("iterations = 2", "iterations = 1")), tmp_path, backend="serial", log=None)
    assert len(one["iterations"]) == 1
    full = run_hpo(spec, tmp_path, backend="serial", log=None)
    assert len(full["iterations"]) == 2
    assert full["iterations"][0] == one["iterations"][0]  # the first iteration was kept, not redone
    it0 = full["iterations"][0]
    assert len(it0["sets"]) == 6 and all(s is not None for s in it0["scores"])
    best = min(s for it in full["iterations"] for s in it["scores"])
    assert full["best"]["score"] == best
    # the elites of iteration 0 define iteration 1's distribution
    order = np.argsort(it0["scores"])[:2]
    mu = np.mean([math.log(it0["sets"][i]["shift"]) for i in order])
    assert it0["distribution_after"]["log_mu"]["shift"] == pytest.approx(mu)
    assert json.loads((tmp_path / "toy_hpo" / "hpo.json").read_text()) == full
    assert len(list((tmp_path / "toy_hpo").glob("iter*/*/result.json"))) == 12


@pytest.mark.parametrize(
    "text, word",
    [
        (SPEC.replace("seed = 3", "seed = 3\nbogus = 1"), "bogus"),
        (SPEC.replace("sigma0 = [0.001, 3.0]", "sigma0 = [3.0]"), "sigma0"),
        (SPEC.replace("elite = 2", "elite = 9"), "elite"),
        (SPEC.replace("[cem]", "[cem]\npopulation = 3"), "population"),
    ],
)
def test_bad_hpo_specs_are_named(text, word):
    with pytest.raises(SpecError, match=word):
        parse_hpo(text)


def test_bad_bounds_are_named():
    with pytest.raises(ValueError, match="lr"):
        LogNormalCEM({"lr": (0.0, 1.0)})


def test_budget_tables_apply_and_a_missing_one_means_no_search(tmp_path):
    text = SPEC + "[quick]\nsets = 3\nelite = 1\ngenerations = 2\n"
    quick = parse_hpo(text, budget="quick")
    assert (quick.sets, quick.elite, quick.base["generations"]) == (3, 1, 2)
    assert quick.budgets == ("paper", "quick") and quick.trainings == 3 * 2
    assert parse_hpo(text, quick=True) == quick
    assert parse_hpo(text).sets == 6
    path = tmp_path / "toy_hpo.toml"
    path.write_text(text)
    assert search_at(path, "quick").name == "toy_hpo-quick"
    assert search_at(path, "paper").name == "toy_hpo"
    assert search_at(path, "medium") is None  # no [medium] table
    with pytest.raises(ValueError, match="budget"):
        parse_hpo(text, budget="huge")


def test_every_shipped_search_has_the_paper_and_quick_budgets():
    names = available_searches()
    assert {"fig6_hpo_muscle", "fig6_hpo_torque"} <= set(names)
    for name in names:
        assert search_at(name, "quick").name == f"{name}-quick"
        assert load_hpo(name).budgets[:2] == ("paper", "quick")


def test_reproduce_runs_a_search_and_links_its_figures(tmp_path):
    """``reproduce`` runs a search at a budget its spec has and puts its Fig. 6 figures on the
    page; at a budget it lacks, the page says so, with the paper budget's trainings."""
    from myomorph.experiments import reproduce as reproduce_mod
    from myomorph.report.hpo import describe

    path = tmp_path / "toy_hpo.toml"
    path.write_text(SPEC + "[quick]\nsets = 3\nelite = 1\ngenerations = 2\n")
    out, docs = tmp_path / "out", tmp_path / "docs"
    page = reproduce_mod.reproduce(
        out, "quick", specs=[], searches=[str(path)], backend="serial", claims=(), publish=docs, log=lambda m: None
    ).read_text()
    record = json.loads((out / "toy_hpo-quick" / "hpo.json").read_text())
    assert len(record["iterations"]) == 2
    score, about = describe(record)  # what the figures say they show
    assert score == "best_cost"
    assert about.startswith(
        "toy_hpo-quick: best_cost (lower is better) of each sampled set, one training each (seed 3)"
    )
    assert about.endswith("CEM 3 sets, 1 elite, 2 iterations")
    line = next(line for line in page.splitlines() if line.startswith("- [toy_hpo]"))
    assert "search: 2 of 2 CEM iterations of 3 sets (6 of 6 trainings)" in line
    assert "hpo_histograms.png" in line and "hpo_radar.png" in line
    assert f"best best_cost {record['best']['score']:.4g}" in line
    assert re.search(r"code: ([0-9a-f]{7}(\+modified)?|unknown) \(6\)", line)
    published = (docs / "results.md").read_text()
    links = re.findall(r"\]\((results/[^)]+)\)", published)
    assert "results/toy_hpo_hpo_radar.png" in links
    assert all((docs / link).is_file() for link in links)
    medium = reproduce_mod.reproduce(out, "medium", specs=[], searches=[str(path)], claims=(), log=lambda m: None)
    text = medium.read_text()
    assert "Hyperparameter searches without a `medium` budget" in text
    assert "toy_hpo (paper budget: 12 trainings)" in text
    assert not (out / "toy_hpo-medium").exists()


def test_the_hpo_command_runs_the_quick_search_and_names_a_missing_table(tmp_path, capsys):
    from myomorph.cli import main

    path = tmp_path / "toy_hpo.toml"
    path.write_text(SPEC + "[quick]\nsets = 2\nelite = 1\niterations = 1\ngenerations = 2\n")
    assert main(["hpo", str(path), "--quick", "--backend", "serial", "--out", str(tmp_path / "out")]) == 0
    assert len(json.loads((tmp_path / "out" / "toy_hpo-quick" / "hpo.json").read_text())["iterations"]) == 1
    assert "best best_cost" in capsys.readouterr().out
    path.write_text(SPEC)
    assert main(["hpo", str(path), "--quick", "--out", str(tmp_path / "out")]) == 2
    assert "no [quick] table" in capsys.readouterr().err
