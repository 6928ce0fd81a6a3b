"""Run-directory integrity (issue 12): damaged metrics, unwritable dirs, corrupt files."""

import csv
import json

import pytest

from myomorph.experiments import run_spec
from myomorph.experiments.store import read_events

SPEC = """
name = "damage"
learner = "toy-cmaes"
seeds = [1]
[base]
function = "sphere"
dim = 3
generations = 12
"""


def _rows(path):
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def _damage(path, how):
    data = path.read_bytes()
    lines = data.split(b"\n")
    if how == "truncate":  # the file cut after 8 of 12 rows
        path.write_bytes(b"\n".join(lines[:9]) + b"\n")
    elif how == "tear":  # cut in the middle of row 7
        path.write_bytes(b"\n".join(lines[:7]) + b"\n" + lines[7][: len(lines[7]) // 2])
    elif how == "hole":  # rows 5-8 lost in the middle
        path.write_bytes(b"\n".join(lines[:5] + lines[9:]))
    elif how == "delete":
        path.unlink()


@pytest.mark.parametrize("how", ["truncate", "tear", "hole", "delete"])
def test_damaged_metrics_of_an_interrupted_run_are_recomputed(tmp_path, how, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    first = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    run_dir = first.runs[0].dir
    good = _rows(run_dir / "metrics.csv")
    assert len(good) == 12
    (run_dir / "result.json").unlink()  # interrupted after its last checkpoint
    _damage(run_dir / "metrics.csv", how)
    capsys.readouterr()
    again = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    assert again.ok
    assert _rows(run_dir / "metrics.csv") == good  # all 12 rows, the same numbers
    events = [e for e in read_events(run_dir) if e["event"] == "metrics_damaged"]
    assert len(events) == 1 and events[0]["action"] == "recompute"
    assert events[0]["expected_rows"] == 12
    err = capsys.readouterr().err
    assert "metrics.csv" in err and "recomput" in err


def test_report_flags_runs_whose_metrics_are_not_contiguous(tmp_path):
    from myomorph.report import report
    from myomorph.report.load import load_sweep

    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace("seeds = [1]", "seeds = [1, 2]"))
    res = run_spec(spec, tmp_path / "out", backend="serial", log=None)
    bad, ok = res.runs[0].dir, res.runs[1].dir
    _damage(bad / "metrics.csv", "hole")
    sweep = load_sweep(res.dir)
    problems = {r.run_id: r.metrics_problem for r in sweep.runs}
    assert problems[ok.name] is None
    assert "generation" in problems[bad.name] and "missing" in problems[bad.name]
    page = report(res.dir).read_text()
    assert "not contiguous" in page and bad.name in page and ok.name not in page.split(
        "not contiguous")[1].split("\n\n")[0]
