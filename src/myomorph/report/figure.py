"""A matplotlib figure on the Agg canvas, without pyplot's global state (shared by report/)."""

from __future__ import annotations

from pathlib import Path


def new_figure(**kwargs):
    """``matplotlib.figure.Figure(**kwargs)`` attached to an Agg canvas (``fig.savefig`` works)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def default_out(sweep_dir: Path, out, name: str) -> Path:
    """``out``, or ``SWEEP_DIR/report/<name>``; its folder is created."""
    path = Path(out) if out else Path(sweep_dir) / "report" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    return path
