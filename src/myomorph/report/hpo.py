"""Fig. 6 / Suppl. Fig. 14: a CEM search's returns and sampled parameters, from its ``hpo.json``.

``plot_hpo(search_dir)`` writes ``report/hpo_histograms.png`` (the scores of all sampled sets at
iterations 1, 2 and 7, as far as the search got) and ``report/hpo_radar.png`` (one radar per
iteration: a spoke per hyperparameter, the radius log10 of the value rescaled to the range
sampled over the whole search, each set's polygon coloured by its score relative to the best:
``(score - worst) / (best - worst)``, 1 = the best set). ``myomorph hpo-report DIR`` runs it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from myomorph.report.figure import default_out, new_figure

ITERATIONS = (1, 2, 7)


def load_record(search_dir: Path) -> dict:
    """``hpo.json`` of a search directory (FileNotFoundError naming it if missing)."""
    path = Path(search_dir) / "hpo.json"
    if not path.exists():
        raise FileNotFoundError(f"no hpo.json in {search_dir} (run `myomorph hpo SPEC --out ...` first)")
    record = json.loads(path.read_text())
    if not record.get("iterations"):
        raise ValueError(f"{path}: no finished iteration")
    return record


def _shown(record: dict, iterations) -> list[dict]:
    its = record["iterations"]
    return [its[i - 1] for i in iterations if 0 < i <= len(its)] or [its[-1]]


def relative_scores(record: dict) -> tuple[float, float]:
    """(worst, best) finite score over the whole search; best is ``record["best"]``'s."""
    scores = [s for it in record["iterations"] for s in it["scores"] if s is not None]
    best = record.get("best", {}).get("score", max(scores))
    worst = min(scores) if best >= max(scores) else max(scores)  # maximised or minimised
    return worst, best


def _wrap(text: str, fig) -> str:
    """``text`` in lines that fit the width of ``fig`` at a font size of 8."""
    import textwrap

    return textwrap.fill(text, width=max(40, int(17 * fig.get_figwidth())))


def describe(record: dict) -> tuple[str, str]:
    """(the score's name, a line saying what a search's figures show: search, score, seeds,
    budget per training) from ``record["search"]``; a record written before it existed gives
    ("score", "")."""
    search = record.get("search")
    if not search:
        return "score", ""
    steps = search.get("base", {}).get("steps")
    budget = f", {steps:,} env steps per training" if isinstance(steps, int) else ""
    best = "higher" if search.get("maximize", True) else "lower"
    return search["score"], (
        f"{search['name']}: {search['score']} ({best} is better) of each sampled set, one training "
        f"each (seed {search['seed']}{budget}); CEM {search['sets']} sets, {search['elite']} elite, "
        f"{search['iterations']} iterations"
    )


def plot_hpo(search_dir: str | Path, out: str | Path | None = None, iterations=ITERATIONS) -> list[Path]:
    """Write the histogram and radar figures of a search; returns their paths."""
    search_dir = Path(search_dir)
    record = load_record(search_dir)
    shown = _shown(record, iterations)
    worst, best = relative_scores(record)
    out_dir = Path(out) if out else search_dir / "report"
    score, about = describe(record)
    paths = []

    fig = new_figure(figsize=(3.2 * len(shown), 2.8), constrained_layout=True)
    axes = np.atleast_1d(fig.subplots(1, len(shown), sharex=True))
    finite = [s for it in shown for s in it["scores"] if s is not None]
    bins = np.linspace(min(finite), max(finite), 16) if finite and min(finite) < max(finite) else 10
    for ax, it in zip(axes, shown):
        scores = [s for s in it["scores"] if s is not None]
        ax.hist(scores, bins=bins, color="tab:blue", alpha=0.8)
        ax.set(title=f"iteration {it['iteration'] + 1} ({len(scores)} sets)", xlabel=score)
    axes[0].set_ylabel("sets")
    fig.suptitle(_wrap(about, fig), fontsize=8)
    paths.append(default_out(search_dir, out_dir / "hpo_histograms.png", "hpo_histograms.png"))
    fig.savefig(paths[-1], dpi=90)

    names = list(shown[0]["sets"][0])
    logs = {n: np.log10([s[n] for it in record["iterations"] for s in it["sets"]]) for n in names}
    lo = {n: float(v.min()) for n, v in logs.items()}
    span = {n: float(v.max() - v.min()) or 1.0 for n, v in logs.items()}
    angles = np.linspace(0, 2 * np.pi, len(names), endpoint=False)
    fig = new_figure(figsize=(3.4 * len(shown) + 1.2, 3.6), constrained_layout=True)
    from matplotlib import cm
    from matplotlib.colors import Normalize

    cmap = cm.get_cmap("viridis") if hasattr(cm, "get_cmap") else __import__("matplotlib").colormaps["viridis"]
    polar = []
    for k, it in enumerate(shown):
        ax = fig.add_subplot(1, len(shown), k + 1, projection="polar")
        polar.append(ax)
        order = np.argsort([(-np.inf if s is None else abs(s - worst)) for s in it["scores"]])
        for i in order:  # the best drawn last (on top)
            s, values = it["scores"][i], it["sets"][i]
            rel = 0.0 if s is None or best == worst else (s - worst) / (best - worst)
            r = [(np.log10(values[n]) - lo[n]) / span[n] for n in names]
            ax.plot(np.append(angles, angles[0]), np.append(r, r[0]), color=cmap(rel), lw=0.8, alpha=0.8)
        ax.set_xticks(angles)
        ax.set_xticklabels([n.split(".")[-1] for n in names], fontsize=7)
        ax.tick_params(axis="x", pad=1)
        ax.set_yticklabels([])
        ax.set_title(f"iteration {it['iteration'] + 1}", fontsize=9)
    fig.colorbar(
        cm.ScalarMappable(norm=Normalize(0.0, 1.0), cmap=cmap),
        ax=polar,
        shrink=0.7,
    ).set_label("(score - worst) / (best - worst)", fontsize=8)
    fig.suptitle(
        _wrap(
            f"{about}. Radius: log10 of the value over the range sampled; colour: {score} relative to the best.", fig
        ),
        fontsize=8,
    )
    paths.append(default_out(search_dir, out_dir / "hpo_radar.png", "hpo_radar.png"))
    fig.savefig(paths[-1], dpi=90)
    return paths


__all__ = ["ITERATIONS", "describe", "load_record", "plot_hpo", "relative_scores"]
