"""Figures without pyplot's global state: an Agg canvas per figure, PNG out."""
from __future__ import annotations

import pathlib

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..storage.safe_write import replaced_atomically

DPI = 120


def new_figure(width_in: float = 6.0, height_in: float = 4.5, nrows: int = 1, ncols: int = 1):
    """(Figure, axes) on an Agg canvas."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=(nrows == 1 and ncols == 1))
    return fig, axes


def save_png(fig: Figure, path) -> pathlib.Path:
    """Write fig as PNG; returns the path."""
    path = pathlib.Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"plots are written as PNG; {path} does not end in .png")
    with replaced_atomically(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")
    return path
