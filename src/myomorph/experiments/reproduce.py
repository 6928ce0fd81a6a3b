"""``myomorph reproduce``: run every study spec at one budget, report each, write the claims page.

``reproduce(out, budget="quick")`` runs (or resumes: finished runs are skipped, as with
``myomorph run``) every shipped study spec at that budget, writes each sweep's report
(``OUT/<sweep>/report/report.md`` and its figures) and one page, ``OUT/reproduce-<budget>.md``,
linking every sweep's report and figures, with the claims table of
:mod:`myomorph.experiments.claims` (verdicts computed from the runs' statistics).

Some studies have a second stage generated from the first one's results (:data:`FOLLOW_UPS`):
once such a study's sweep has finished, ``reproduce`` writes the generated spec and runs it into
the same output root (e.g. Suppl. Fig. 12: the torque Biped's sweep over the tau_max that the
muscle policies of ``fig12_hopping_fmax`` used, :mod:`myomorph.studies.hopping_fmax`). The
generated spec is run as written (it holds the first stage's resolved budget), so its sweep is
``OUT/<generated name>``, e.g. ``fig12_hopping_fmax-quick_torque``.

The hyperparameter searches (the HPO specs of ``specs/hpo/``: Fig. 6, Suppl. Fig. 14) run after
the sweeps, at the budgets their specs have a table for (``paper`` and, for the shipped ones,
``quick``), into ``OUT/<name>[-quick]``; the page links each one's histogram and radar figures
(:func:`myomorph.report.hpo.plot_hpo`) and lists the searches that have no table for the budget,
with how many trainings their paper budget takes.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from myomorph.report import report
from myomorph.studies import hopping_fmax

from myomorph.report.load import load_sweep
from myomorph.rundir import store

from .claims import CLAIMS, Claim, claims_table, evaluate
from .hpo import available_searches, load_hpo, run_hpo, search_at
from .queues import QueueError, run_queues
from .runner import SweepResult, run_spec, sweep_statuses
from .spec import available_specs, check_budget, load_spec

#: Shipped specs that are not studies of the paper.
NOT_STUDIES = ("toy",)


@dataclass(frozen=True)
class FollowUp:
    """A sweep generated from a finished study's sweep (not a shipped spec).

    Attributes:
        spec: the shipped study it follows.
        write: ``write(sweep_dir) -> path``: writes the generated spec from the finished sweep
            ``sweep_dir`` and returns the spec file's path.
        sweep: the generated sweep's directory name, ``{sweep}`` standing for the study's
            (the pattern a claim's ``b_sweep`` uses).
    """

    spec: str
    write: Callable[[Path], Path]
    sweep: str


#: The generated second stages (module docstring).
FOLLOW_UPS: tuple[FollowUp, ...] = (
    FollowUp("fig12_hopping_fmax", hopping_fmax.write_torque_spec, hopping_fmax.torque_sweep_name("{sweep}")),
)


def run_follow_ups(
    name: str,
    sweep_dir: Path,
    out: Path,
    *,
    backend: str = "process",
    workers: int | None = None,
    address: str | None = None,
    log=None,
) -> dict[str, str]:
    """Generate and run the :data:`FOLLOW_UPS` of study ``name`` whose sweep ``sweep_dir`` has
    finished (every run done); returns generated sweep name -> its status line. A sweep with
    unfinished runs generates nothing (its peak torques would be partial): that is logged."""
    log = log or (lambda msg: None)
    status = {}
    for follow in (f for f in FOLLOW_UPS if f.spec == name):
        target = follow.sweep.format(sweep=sweep_dir.name)
        sweep = load_sweep(sweep_dir)
        unfinished = [r.run_id for r in sweep.runs if r.status != "done"]
        if unfinished:
            log(f"{target}: not generated, {len(unfinished)} runs of {sweep_dir.name} are not done")
            status[target] = f"not generated ({len(unfinished)} runs of {sweep_dir.name} not done)"
            continue
        path = follow.write(sweep_dir)
        log(f"{target}: generated {path}")
        result = run_spec(path, out, budget="paper", backend=backend, workers=workers, address=address, log=log)
        status[target] = str(result)
    return status


def study_specs() -> list[str]:
    """The shipped study specs (every shipped spec but :data:`NOT_STUDIES`)."""
    return [s for s in available_specs() if s not in NOT_STUDIES]


def reproduce(
    out: str | Path,
    budget: str = "quick",
    *,
    specs: list[str] | None = None,
    backend: str = "process",
    workers: int | None = None,
    address: str | None = None,
    claims: tuple[Claim, ...] = CLAIMS,
    run: bool = True,
    publish: str | Path | None = None,
    preface: str = "",
    reuse: bool = True,
    queues: int = 1,
    pages: bool = True,
    searches: list[str] | None = None,
    log=None,
) -> Path | None:
    """Run the study specs at ``budget`` into ``out``, report them, write the claims page.

    Args:
        out: the output root (each sweep in ``out/<name>[-quick|-medium]``).
        budget: ``quick``, ``medium`` or ``paper``.
        specs: the spec names to run (default :func:`study_specs` and every shipped search);
            names of shipped HPO specs among them are searches. Claims of other specs are
            still evaluated from whatever sweeps ``out`` holds.
        backend, workers, address: as for ``myomorph run``.
        claims: the claims to check.
        run: False only reports and evaluates (nothing is computed).
        publish: also write ``publish/results.md``, the same page with small copies of the
            figures in ``publish/results/`` (for a repository's docs, e.g. ``docs``).
        preface: markdown put under the page's title (what was run, what is missing).
        reuse: runs not started yet adopt finished runs (or trainings) of the other sweeps
            in ``out`` (:mod:`myomorph.experiments.reuse`), as for ``myomorph run``.
        queues: with 2 or more, compute with that many processes side by side, each one
            worker over every spec in order (:mod:`myomorph.experiments.queues`: no core
            waits at a spec's end), then report once; the process backend only.
        pages: False computes only (no reports, no page; what each queue process does).
        searches: the HPO specs (names or files) to run and report (default: those among
            ``specs``, every shipped one when ``specs`` is None); they run after the sweeps (on
            ``queues`` workers when queues > 1), where the spec has a table for ``budget``.

    Returns:
        The page's path, ``out/reproduce-<budget>.md`` (None with ``pages=False``).

    Raises:
        QueueError: a queue process failed (raised after the page is written).
    """
    check_budget(budget)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    if isinstance(queues, bool) or not isinstance(queues, int) or queues < 1:
        raise ValueError(f"queues must be a positive int, got {queues!r}")
    shipped_searches = available_searches()
    if searches is None:
        searches = shipped_searches if specs is None else [n for n in specs if n in shipped_searches]
    names = [n for n in specs if n not in searches] if specs is not None else study_specs()
    # the searches by name: (at this budget or None, at the paper's); a bad search spec fails here
    at_budget = {}
    for searched in searches:
        paper = load_hpo(searched)
        at_budget[paper.name] = (search_at(searched, budget), paper)
    status: dict[str, str] = {}
    queue_error = None
    compute = run
    if run and queues > 1:
        if backend != "process":
            raise ValueError(f"queues start local processes (backend 'process'), not {backend!r}: use workers")
        for name in names:  # a bad spec is an error here, not in every queue
            load_spec(name)
        try:
            if names:
                run_queues(out, budget, names, queues, reuse=reuse, log=log)
        except QueueError as exc:
            queue_error = exc
        run = False  # computed: what follows reports
    for name in names:
        spec = load_spec(name)
        if run:
            result = run_spec(
                spec, out, budget=budget, backend=backend, workers=workers, address=address, reuse=reuse, log=log
            )
            status[name] = str(result)
            status.update(
                run_follow_ups(
                    name,
                    out / spec.sweep_name(budget=budget),
                    out,
                    backend=backend,
                    workers=workers,
                    address=address,
                    log=log,
                )
            )
    if compute:
        hpo_workers = queues if queues > 1 else workers
        hpo_backend = backend if queues == 1 else "process"
        for searched in (hs for hs, _ in at_budget.values() if hs is not None):
            run_hpo(searched, out, backend=hpo_backend, workers=hpo_workers, address=address, log=log)
    if not pages:
        return None
    reports: dict[str, Path] = {}
    sweeps: dict[str, Path] = {}  # page name -> sweep directory: the studies, then their follow-ups
    for name in sorted(set(names) | {c.spec for c in claims}):
        sweeps[name] = out / load_spec(name).sweep_name(budget=budget)
    generated = {follow.sweep.format(sweep=sweeps[follow.spec].name) for follow in FOLLOW_UPS if follow.spec in sweeps}
    sweeps.update({g: out / g for g in sorted(generated)})
    for name, sweep_dir in sweeps.items():
        if (sweep_dir / "sweep.json").exists():
            if name not in status and name not in generated:  # e.g. with --report-only
                status[name] = run_counts(load_spec(name), budget, sweep_dir)
            if not any(sweep_dir.glob(f"*/{store.RESULT}")):  # figures of unfinished runs only: none
                continue
            try:
                reports[name] = report(sweep_dir)
            except (FileNotFoundError, ValueError) as exc:
                log(f"{name}: no report ({exc})")
                continue
            draw_study_figures(sweep_dir, log=lambda msg, name=name: log(f"{name}: {msg}"))
    results = [evaluate(c, out / load_spec(c.spec).sweep_name(budget=budget), budget) for c in claims]
    figures = {name: sorted(reports[name].parent.glob("*.png")) for name in reports}
    codes = {name: provenance(sweep_dir) for name, sweep_dir in sweeps.items()}
    missing = sorted(set(names) - set(reports))
    not_at_budget = []
    for name, (searched, paper) in at_budget.items():
        if searched is None:
            not_at_budget.append(f"{name} (paper budget: {paper.trainings} trainings)")
            continue
        drawn = report_search(out / searched.name, searched)
        if drawn is None:
            missing.append(name)
            continue
        status[name], figures[name] = drawn
        reports[name] = figures[name][0]
        codes[name] = provenance(out / searched.name, pattern=f"iter*/*/{store.RESULT}")
    pending = sorted(g for g in generated if g not in reports)
    page = out / f"reproduce-{budget}.md"
    page.write_text(
        _page(
            budget,
            results,
            status,
            missing=missing,
            pending=pending,
            not_at_budget=not_at_budget,
            reports={name: str(p.relative_to(out)) for name, p in reports.items()},
            figures={name: [str(f.relative_to(out)) for f in figs] for name, figs in figures.items()},
            codes=codes,
        )
    )
    if publish is not None:
        _publish(
            Path(publish),
            budget,
            results,
            status,
            figures,
            preface,
            missing=missing,
            pending=pending,
            not_at_budget=not_at_budget,
            codes=codes,
        )
    if queue_error is not None:
        raise queue_error
    return page


#: The figures beyond the learning curves: (a file some run of the sweep wrote, the function
#: that draws the sweep's figure from such files into ``SWEEP/report/``, what it shows).
STUDY_FIGURES: tuple[tuple[str, str, str], ...] = (
    ("mpc_trajectory.npz", "myomorph.report.mpc:plot_sweep", "MPC cost over time (Fig. 7, 9, 13)"),
    ("mpc_trajectory.npz", "myomorph.report.squat_force:plot_sweep", "hip height under the hip force (Fig. 9)"),
    ("robustness.npz", "myomorph.report.robustness:plot_sweep", "trajectories under the loads (Fig. 8)"),
    ("forces.npz", "myomorph.report.forces:plot_sweep", "hopping under random forces (Fig. 10)"),
)


def draw_study_figures(sweep_dir: Path, log: Callable[[str], None] = lambda msg: None) -> list[Path]:
    """Draw the :data:`STUDY_FIGURES` whose files the sweep's runs wrote (into its
    ``report/``, where the page picks up every PNG); returns their paths. A figure that does
    not apply to the sweep (its function finds nothing to draw: the hip-force one for an MPC
    sweep without hip forces) is left out; one that cannot be drawn is logged and left out."""
    import importlib

    drawn = []
    for filename, where, what in STUDY_FIGURES:
        if not any(Path(sweep_dir).glob(f"*/{filename}")):
            continue
        module, function = where.split(":")
        try:
            drawn.append(getattr(importlib.import_module(module), function)(Path(sweep_dir)))
        except FileNotFoundError:  # no run holds what this figure draws: it does not apply
            continue
        except (ValueError, KeyError, OSError) as exc:
            log(f"no figure of the {what} ({type(exc).__name__}: {exc})")
    return drawn


def provenance(sweep_dir: Path, pattern: str = f"*/{store.RESULT}") -> str:
    """The code a sweep's finished runs were computed with, from their ``versions.json``: e.g.
    ``code: 273074b (34), 77260b0 (2)``, most runs first; runs computed from a modified working
    tree are counted as such (``77260b0+modified``), runs without a git state as ``unknown``.
    Empty when no run has finished. ``pattern`` finds the runs' results below ``sweep_dir``
    (a search's are one level deeper, in its iterations' sweeps)."""
    counts: dict[str, int] = {}
    for result in sorted(Path(sweep_dir).glob(pattern)):
        try:
            versions = store.read_json(result.parent / store.VERSIONS, {}) or {}
        except store.CorruptFile:
            versions = {}
        commit = str(versions.get("myomorph_git") or "")
        label = (commit[:7] + ("+modified" if versions.get("myomorph_git_dirty") else "")) if commit else "unknown"
        counts[label] = counts.get(label, 0) + 1
    if not counts:
        return ""
    return "code: " + ", ".join(f"{k} ({n})" for k, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def report_search(search_dir: Path, searched) -> tuple[str, list[Path]] | None:
    """The status line and figures (:func:`myomorph.report.hpo.plot_hpo`, drawn into
    ``search_dir/report/``) of the search ``searched`` in ``search_dir``; None when it has no
    finished iteration."""
    from myomorph.report.hpo import load_record, plot_hpo

    try:
        record = load_record(search_dir)
    except (FileNotFoundError, ValueError):
        return None
    done = len(record["iterations"])
    best = record.get("best", {}).get("score")
    line = (
        f"search: {done} of {searched.iterations} CEM iterations of {searched.sets} sets "
        f"({done * searched.sets} of {searched.trainings} trainings), best {searched.score} {best:.4g}"
        if best is not None
        else f"search: {done} of {searched.iterations} CEM iterations, no finished training"
    )
    return line, plot_hpo(search_dir)


def run_counts(spec, budget: str, sweep_dir: Path) -> str:
    """How far a spec's sweep is, read from its run directories now: e.g. ``8 runs: 4 done,
    2 running, 2 pending`` (a sweep another process is computing shows its runs as running)."""
    statuses = sweep_statuses(spec.expand(budget=budget), sweep_dir)
    return SweepResult(spec.name, sweep_dir, budget == "quick", statuses).count_text


def _page(
    budget: str,
    results: list,
    status: dict[str, str],
    *,
    missing: list[str],
    pending: list[str],
    reports: dict[str, str],
    figures: dict[str, list[str]],
    preface: str = "",
    codes: dict[str, str] | None = None,
    not_at_budget: list[str] = (),
) -> str:
    """The claims page: title, how it was made, ``preface``, the claims table (each study linked
    to ``reports[name]``), then one line per study: its status, the code its runs were computed
    with (``codes[name]``, :func:`provenance`) and links to its ``figures``."""
    codes = codes or {}
    lines = [
        f"# Reproduction at the `{budget}` budget",
        "",
        f"Generated by `myomorph reproduce --budget {budget}` on "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}. Verdicts are computed from the "
        "statistics (myomorph.experiments.claims): reproduced / not reproduced / inconclusive "
        "when the 95 % CIs overlap (some_better rows: when the best runs could be chance, an "
        "exact rank test); RL rows whose runs never solve the task say "
        '"inconclusive (budget)".',
        "",
    ]
    if preface:
        lines += [preface.strip(), ""]
    lines += ["## Claims", ""]
    lines += claims_table(results, reports.get)
    lines += ["", "## Studies", ""]
    for name in sorted(figures):
        figs = ", ".join(f"[{Path(f).name}]({f})" for f in figures[name])
        study = f"[{name}]({reports[name]})" if name in reports else name
        code = codes.get(name, "")
        lines.append(
            f"- {study}: {status.get(name, 'reported')}"
            + (f"; {code}" if code else "")
            + (f"; figures: {figs}" if figs else "")
        )
    if missing:
        lines += ["", "Not reported (no finished run): " + ", ".join(missing)]
    if not_at_budget:
        lines += [
            "",
            f"Hyperparameter searches without a `{budget}` budget (their specs have the paper's and a "
            "quick one: `myomorph hpo NAME [--quick] --out DIR`, then `myomorph hpo-report DIR/NAME`): "
            + ", ".join(not_at_budget),
        ]
    if pending:
        lines += [
            "",
            "Generated sweeps not run yet: " + "; ".join(f"{g}: {status.get(g, 'no sweep')}" for g in pending),
        ]
    return "\n".join(lines) + "\n"


#: The width (pixels) of a published figure: small PNGs for a repository's docs.
PUBLISHED_WIDTH = 900


def _publish(
    dest: Path,
    budget: str,
    results: list,
    status: dict[str, str],
    figures: dict[str, list[Path]],
    preface: str,
    *,
    missing: list[str],
    pending: list[str],
    not_at_budget: list[str] = (),
    codes: dict[str, str] | None = None,
) -> Path:
    """Write ``dest/results.md`` (the claims page) with every study's figures copied, scaled to
    at most :data:`PUBLISHED_WIDTH` pixels wide and to 256 colours, to ``dest/results/<study>_<figure>.png``; the
    page links only those copies (a sweep's own report stays in the output root). Earlier PNGs
    in ``dest/results/`` are removed."""
    from PIL import Image

    assets = dest / "results"
    assets.mkdir(parents=True, exist_ok=True)
    for old in assets.glob("*.png"):  # the folder is this page's: no figure of an earlier one stays
        old.unlink()
    published: dict[str, list[str]] = {}
    for name, figs in figures.items():
        published[name] = []
        for fig in figs:
            target = assets / f"{name}_{fig.name}"
            with Image.open(fig) as img:
                if img.width > PUBLISHED_WIDTH:
                    img = img.resize((PUBLISHED_WIDTH, round(img.height * PUBLISHED_WIDTH / img.width)), Image.LANCZOS)
                # an adaptive 256-colour palette: a third of the bytes for line plots
                img.convert("RGB").quantize(256).save(target, optimize=True)
            published[name].append(f"results/{target.name}")
    # a study's link in the table: its first IQM figure (else its first figure)
    main = {n: next((f for f in fs if "_iqm" in f), fs[0]) for n, fs in published.items() if fs}
    page = dest / "results.md"
    page.write_text(
        _page(
            budget,
            results,
            status,
            missing=missing,
            pending=pending,
            not_at_budget=not_at_budget,
            reports=main,
            figures=published,
            preface=preface,
            codes=codes,
        )
    )
    return page


__all__ = [
    "FOLLOW_UPS",
    "FollowUp",
    "NOT_STUDIES",
    "STUDY_FIGURES",
    "draw_study_figures",
    "provenance",
    "report_search",
    "reproduce",
    "run_follow_ups",
    "study_specs",
]
