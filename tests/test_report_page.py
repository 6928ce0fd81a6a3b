"""The report draws from a finished sweep: PNGs, report.md's table, failed runs listed."""

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from myomorph.experiments import LEARNERS, run_spec
from myomorph.experiments.learners import learner
from myomorph.experiments.toy import DEFAULTS, run_toy_cmaes
from myomorph.report import colour_for, report
from myomorph.report.stats import iqm, stratified_bootstrap_ci


@learner(
    defaults={**DEFAULTS, "morphology": "muscle"}, report={"metrics": ["best_cost"], "x": "evaluations", "logy": True}
)
def morph_toy(config, run):
    """toy-cmaes under morphology names; (torque, seed 3) fails."""
    if config["morphology"] == "torque" and run.seed == 3:
        raise ValueError("torque seed 3 breaks")
    conf = {k: v for k, v in config.items() if k != "morphology"}
    conf["function"] = "rosenbrock" if config["morphology"] == "muscle" else "sphere"
    return run_toy_cmaes(conf, run)


SPEC = """
name = "morph"
description = "report test"
learner = "test-morph"
seeds = [1, 2, 3]
[base]
dim = 2
generations = 6
[grid]
morphology = ["muscle", "torque"]
sigma0 = [0.1, 0.5]
"""


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    spec = tmp / "morph.toml"
    spec.write_text(SPEC)
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(LEARNERS, "test-morph", f"{__name__}:morph_toy")
        res = run_spec(spec, tmp / "out", backend="serial", log=None)
    assert res.counts["done"] == 10 and res.counts["failed"] == 2
    # one more run is unfinished: it counts as incomplete, not as done
    unfinished = next(r for r in res.runs if r.cell == {"morphology": "muscle", "sigma0": 0.5} and r.seed == 2)
    (unfinished.dir / "result.json").unlink()
    return res


@pytest.fixture(scope="module")
def drawn(sweep, tmp_path_factory):
    before = {p: p.stat().st_mtime_ns for p in sweep.dir.rglob("*") if p.is_file()}
    figures = []
    original = Figure.savefig

    def capture(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    Figure.savefig = capture
    try:
        page = report(sweep.dir)
    finally:
        Figure.savefig = original
    after = {
        p: p.stat().st_mtime_ns
        for p in sweep.dir.rglob("*")
        if p.is_file() and "report" not in p.relative_to(sweep.dir).parts
    }
    return page, figures, before, after


def table(page_text):
    lines = page_text.splitlines()
    start = lines.index("| morphology | sigma0 | n done | n failed | n incomplete | mean | std | IQM [95% CI] |")
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_report_reads_without_rerunning(drawn):
    page, _, before, after = drawn
    assert after == before  # nothing in the sweep changed, nothing was recomputed


def test_pngs_exist(drawn):
    page, figures, _, _ = drawn
    pngs = sorted(p.name for p in page.parent.glob("*.png"))
    assert pngs == ["best_cost_iqm.png", "best_cost_mean_std.png"]
    for name in pngs:
        data = (page.parent / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
        assert f"]({name})" in page.read_text()


def test_figures_name_statistic_and_seeds_and_use_paper_colours(drawn):
    _, figures, _, _ = drawn
    titles = [f._suptitle.get_text() for f in figures]
    assert "mean ± std" in titles[0] and "IQM, 95% stratified bootstrap CI" in titles[1]
    for fig, title in zip(figures, titles):
        assert "over 2–3 seeds" in title
        panels = [ax for ax in fig.axes if ax.get_visible()]
        assert [ax.get_title() for ax in panels] == ["sigma0=0.1", "sigma0=0.5"]
        labels = [t.get_text() for t in panels[1].get_legend().get_texts()]
        assert labels == ["muscle (n=2, 1 unfinished)", "torque (n=2, 1 failed)"]
        colours = [line.get_color() for line in panels[0].get_lines()]
        assert colours == ["#d62728", "#4e79a7"]
        assert panels[0].get_yscale() == "log"


def test_table_numbers_match_the_results(sweep, drawn):
    page, _, _, _ = drawn
    rows = table(page.read_text())
    assert len(rows) == 4
    for row in rows:
        morphology, sigma0 = row[0], float(row[1])
        runs = [r for r in sweep.runs if r.cell == {"morphology": morphology, "sigma0": sigma0}]
        finals = np.array(
            [
                json.loads((r.dir / "result.json").read_text())["best_cost"]
                for r in runs
                if (r.dir / "result.json").exists()
            ]
        )
        n_failed = sum((r.dir / "error.json").exists() for r in runs)
        n_done = len(finals)
        assert row[2:5] == [str(n_done), str(n_failed), str(3 - n_done - n_failed)]
        mean, std = float(row[5]), float(row[6])
        assert mean == pytest.approx(finals.mean(), rel=1e-5)
        assert std == pytest.approx(np.sqrt(np.mean((finals - finals.mean()) ** 2)), rel=1e-5)
        point, ci = row[7].split(" [")
        low, high = (float(v) for v in ci.rstrip("]").split(", "))
        assert float(point) == pytest.approx(iqm(finals), rel=1e-5)
        want = stratified_bootstrap_ci(finals, iqm)
        assert (low, high) == pytest.approx(want, rel=1e-5)
        assert low <= float(point) <= high
    counts = {(r[0], r[1]): r[2:5] for r in rows}
    assert counts[("torque", "0.1")] == ["2", "1", "0"]
    assert counts[("muscle", "0.5")] == ["2", "0", "1"]


def test_failed_and_incomplete_runs_are_listed(sweep, drawn):
    text = drawn[0].read_text()
    assert "12 runs: 9 done, 2 failed, 1 incomplete" in text
    failed = [r for r in sweep.runs if r.status == "failed"]
    assert "## Failed runs" in text and "## Incomplete runs" in text
    for run in failed:
        assert f"| `{run.run_id}` | 3 | ValueError: torque seed 3 breaks |" in text
    assert "muscle_0.5_s2-" in text.split("## Incomplete runs")[1]


def test_paper_colours():
    values = ["muscle", "torque", "pd", "lowpass-slow", "lowpass_fast", "torque60", "other"]
    got = [colour_for(v, values) for v in values]
    assert got[:6] == ["#d62728", "#4e79a7", "#e28bf3", "#b07aa1", "#59a14f", "#4e79a7"]
    assert got[6] not in got[:6]
    assert colour_for("x", ["x", "y"]) != colour_for("y", ["x", "y"])


def test_report_without_sweep_json(sweep, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(sweep.dir, copy, ignore=shutil.ignore_patterns("sweep.json", "report"))
    text = report(copy, tmp_path / "rep").read_text()
    assert "12 runs: 9 done, 2 failed, 1 incomplete" in text
    with pytest.raises(FileNotFoundError, match="no runs"):
        report(tmp_path / "rep")


def test_grid_values_read_as_on_a_figure():
    from myomorph.report.labels import setting_text, value_text

    assert value_text(0.3) == "0.3" and value_text("muscle") == "muscle" and value_text(3) == "3"
    assert value_text({"kp_max": [300.0, 120.0], "kd_max": 50.0}) == "kp_max 300/120 kd_max 50"
    assert setting_text("env_kwargs", {"timestep": 0.005, "frame_skip": 2}) == "env_kwargs=timestep 0.005 frame_skip 2"


def test_table_values_in_one_legend_read_by_what_differs():
    from myomorph.report.labels import distinct_texts

    layout = {"parallel": 1, "sequential": 10, "torch_threads": 1}
    assert distinct_texts([{**layout, "target_precision": "bfloat16"}, layout]) == [
        "target_precision bfloat16",
        "target_precision default",
    ]
    ranges = [{"kp_max": 300.0, "kd_max": 50.0}, {"kp_max": [300.0, 120.0], "kd_max": [34.0, 10.0]}]
    assert distinct_texts(ranges) == ["kp_max 300 kd_max 50", "kp_max 300/120 kd_max 34/10"]
    assert distinct_texts([layout, dict(layout)]) == ["parallel 1 sequential 10 torch_threads 1"] * 2
    assert distinct_texts([0.05, 0.3]) == ["0.05", "0.3"]
