"""The figures' common ground: a Figure on an Agg canvas, saved as PNG; no pyplot state."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["DPI", "new_figure", "save_png", "tex"]

#: Resolution of every PNG (dots per inch).
DPI = 120


def new_figure(width_in: float, height_in: float, layout: str | None = "constrained") -> Figure:
    """A figure of that size (inches) attached to an Agg canvas (nothing is shown)."""
    fig = Figure(figsize=(width_in, height_in), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (folders made as needed) at :data:`DPI`; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def tex(label: str) -> str:
    """A component label (``2f_o-f_i``) as mathtext."""
    return f"${label}$"
