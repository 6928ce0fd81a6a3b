"""The ``run`` and ``report`` commands, installed on a caller's argparse subparsers."""

import argparse

from myomorph.experiments.cli import add_cli, main

SPEC = """
name = "cli"
learner = "toy-cmaes"
seeds = [1, 2]
[base]
dim = 2
generations = 4
[grid]
fail_at = [-1, 2]
"""


def test_add_cli_installs_run_and_report():
    parser = argparse.ArgumentParser(prog="myomorph")
    sub = parser.add_subparsers(dest="command", required=True)
    add_cli(sub)
    args = parser.parse_args(
        ["run", "toy", "--quick", "--backend", "ray", "--address", "auto", "--workers", "3", "--out", "somewhere"]
    )
    assert (args.spec, args.quick, args.backend, args.address, args.workers, args.out) == (
        "toy",
        True,
        "ray",
        "auto",
        3,
        "somewhere",
    )
    assert callable(args.func) and not args.skip_failed
    args = parser.parse_args(["run", "toy"])
    assert (args.backend, args.out, args.workers, args.address) == ("process", "runs", None, None)
    args = parser.parse_args(["report", "runs/toy"])
    assert args.dir == "runs/toy" and args.out is None and callable(args.func)


def test_main_runs_and_reports(tmp_path, capsys):
    spec = tmp_path / "cli.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert main(["run", str(spec), "--out", str(out), "--backend", "serial"]) == 1  # 2 failed
    assert "failed: " in capsys.readouterr().err
    assert (out / "cli" / "sweep.json").exists()
    assert main(["report", str(out / "cli")]) == 0
    page = capsys.readouterr().out.strip()
    assert page.endswith("report.md") and (out / "cli" / "report" / "report.md").exists()


def test_main_bad_input_exit_code_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.replace("seeds", "seedz"))
    assert main(["run", str(bad), "--out", str(tmp_path), "--backend", "serial"]) == 2
    assert "unknown key 'seedz'" in capsys.readouterr().err
    assert main(["run", "nosuchspec", "--out", str(tmp_path)]) == 2
    assert main(["report", str(tmp_path / "nothing")]) == 2
