"""Command-line entry points ``run`` and ``report``, for the main CLI to install.

The main CLI does::

    sub = parser.add_subparsers(dest="command", required=True)
    myomorph.experiments.cli.add_cli(sub)
    args = parser.parse_args(argv)
    return args.func(args)   # an exit code

``run_spec`` and ``report`` here are the two functions behind the commands.
``python -m myomorph.experiments`` runs the same two commands on their own.
Exit codes: 0 all runs finished, 1 some failed or unfinished, 2 a bad spec or argument,
130 interrupted (Ctrl-C; the interrupted runs resume on the next invocation).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from myomorph.report import report

from .backends import BACKENDS
from .learners import LearnerError
from .queues import honour_interrupts
from .runner import run_spec
from .spec import BUDGETS, SpecError, available_specs

__all__ = ["add_cli", "main", "report", "run_spec"]


def _cmd_run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        print(f"error: --workers must be >= 1, got {args.workers}", file=sys.stderr)
        return 2
    try:
        result = run_spec(
            args.spec,
            Path(args.out),
            quick=args.quick,
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            retry_failed=not args.skip_failed,
            restart_runs=args.restart_run or (),
            budget=args.budget,
            reuse=not args.no_reuse,
        )
    except (SpecError, LearnerError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: run the same command again to resume", file=sys.stderr)
        return 130
    for run in result.runs:
        if run.status == "failed":
            print(f"failed: {run.run_id}: {run.error}", file=sys.stderr)
    return 0 if result.ok else 1


def _cmd_report(args: argparse.Namespace) -> int:
    try:
        path = report(Path(args.dir), Path(args.out) if args.out else None)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .queues import QueueError
    from .reproduce import reproduce

    if args.report_only and (args.compute_only or args.queues > 1):
        print("error: --report-only computes nothing; it takes neither --compute-only nor --queues", file=sys.stderr)
        return 2
    if args.plan:
        return _cmd_plan(args)
    try:
        page = reproduce(
            Path(args.out),
            args.budget,
            specs=args.specs,
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            run=not args.report_only,
            publish=args.publish,
            preface=Path(args.preface).read_text() if args.preface else "",
            reuse=not args.no_reuse,
            queues=args.queues,
            pages=not args.compute_only,
        )
    except (SpecError, LearnerError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except QueueError as exc:
        print(
            f"error: {exc} (the page was written from what finished; run the same command again to resume)",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        print("interrupted: run the same command again to resume", file=sys.stderr)
        return 130
    if page is not None:
        print(page)
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from .hpo import available_searches
    from .plan import format_plan, plan
    from .reproduce import FOLLOW_UPS, study_specs

    searches = available_searches()
    specs = [s for s in args.specs if s not in searches] if args.specs else study_specs()
    try:
        plans = plan(Path(args.out), args.budget, specs)
    except (SpecError, LearnerError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    workers = args.queues if args.queues > 1 else (args.workers or os.cpu_count() or 1)
    print(format_plan(plans, args.out, args.budget, workers=workers))
    later = sorted({f.spec for f in FOLLOW_UPS} & {p.spec for p in plans})
    if later:
        print(f"not counted: the sweeps generated once {', '.join(later)} has finished (reproduce.FOLLOW_UPS)")
    skipped = sorted(set(args.specs or searches) & set(searches))
    if skipped:
        print(f"not counted: the hyperparameter searches {', '.join(skipped)} (their runs are sampled as they go)")
    return 0


_NO_REUSE_HELP = (
    "do not adopt finished runs of other sweeps in DIR that are the same computation (or the same "
    "training) as a run not started yet: compute every run here"
)


def add_cli(subparsers) -> None:
    """Add the ``run``, ``report`` and ``reproduce`` commands to an argparse subparsers object."""
    run = subparsers.add_parser(
        "run",
        help="run (or resume) an experiment sweep",
        description="Run every run of a spec that is not finished: finished runs are skipped, "
        "interrupted ones resume from their checkpoint, failed ones are retried "
        f"(unless --skip-failed). Shipped specs: {', '.join(available_specs())}.",
    )
    run.add_argument("spec", help="a spec file (.toml) or the name of a shipped spec")
    run.add_argument(
        "--out", default="runs", metavar="DIR", help="output root; the sweep goes to DIR/<name>[-quick] (default: runs)"
    )
    run.add_argument("--quick", action="store_true", help="apply the spec's [quick] overrides (= --budget quick)")
    run.add_argument(
        "--budget",
        choices=BUDGETS,
        default=None,
        help="the spec's budget table: quick, medium or paper (default: paper; the "
        "sweep goes to DIR/<name>[-quick|-medium])",
    )
    run.add_argument("--backend", choices=BACKENDS, default="process", help="where runs execute (default: process)")
    run.add_argument("--workers", type=int, default=None, metavar="N", help="parallel runs (default: all cores)")
    run.add_argument(
        "--address", default=None, metavar="ADDR", help="Ray cluster address (default: start a local cluster)"
    )
    run.add_argument(
        "--skip-failed", action="store_true", help="leave previously failed runs failed instead of retrying them"
    )
    run.add_argument("--no-reuse", action="store_true", help=_NO_REUSE_HELP)
    run.add_argument(
        "--restart-run",
        action="append",
        metavar="ID",
        help="compute this run again from the start (its result, checkpoint and metrics are discarded); repeatable",
    )
    run.set_defaults(func=_cmd_run)

    rep = subparsers.add_parser(
        "report",
        help="figures and report.md from a sweep directory",
        description="Read the run directories of a sweep (never re-runs) and write figures and report.md.",
    )
    rep.add_argument("dir", metavar="DIR", help="a sweep directory (OUT/<name>)")
    rep.add_argument("--out", default=None, metavar="DIR", help="where to write the report (default: DIR/report)")
    rep.set_defaults(func=_cmd_report)

    rp = subparsers.add_parser(
        "reproduce",
        help="run every study spec at a budget and write the claims page",
        description="Run (or resume) every shipped study spec at the budget, report each sweep and "
        "write OUT/reproduce-<budget>.md: links to every figure and the claims table.",
    )
    rp.add_argument("--budget", choices=BUDGETS, default="quick", help="each spec's budget table (default: quick)")
    rp.add_argument("--out", default="runs", metavar="DIR", help="output root (default: runs)")
    rp.add_argument("--backend", choices=BACKENDS, default="process", help="where runs execute")
    rp.add_argument("--workers", type=int, default=None, metavar="N", help="parallel runs")
    rp.add_argument(
        "--queues",
        type=int,
        default=1,
        metavar="N",
        help="compute with N processes side by side, one worker each, every one taking the next run "
        "no other holds, over all specs in order (no core waits at a spec's end); then report once",
    )
    rp.add_argument("--address", default=None, metavar="ADDR", help="Ray cluster address")
    rp.add_argument(
        "--specs",
        nargs="+",
        default=None,
        metavar="SPEC",
        help="only these specs; names of HPO specs (specs/hpo/) are searches (default: every study spec and search)",
    )
    rp.add_argument(
        "--report-only", action="store_true", help="compute nothing: report the sweeps in DIR and evaluate the claims"
    )
    rp.add_argument(
        "--compute-only", action="store_true", help="compute, but write no reports and no page (what each queue does)"
    )
    rp.add_argument(
        "--plan",
        action="store_true",
        help="compute nothing: per spec, the runs done, to adopt, running, interrupted, failed and not "
        "started, and the compute time left, estimated from the finished runs (on --queues, else "
        "--workers, cores)",
    )
    rp.add_argument("--no-reuse", action="store_true", help=_NO_REUSE_HELP)
    rp.add_argument(
        "--publish",
        default=None,
        metavar="DOCS",
        help="also write DOCS/results.md, the page with small copies of the figures in DOCS/results/",
    )
    rp.add_argument("--preface", default=None, metavar="FILE", help="markdown to put under the published page's title")
    rp.set_defaults(func=_cmd_reproduce)


def main(argv: list[str] | None = None) -> int:
    honour_interrupts()  # a queue of ``reproduce --queues`` is stopped by SIGINT
    parser = argparse.ArgumentParser(prog="python -m myomorph.experiments")
    add_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
