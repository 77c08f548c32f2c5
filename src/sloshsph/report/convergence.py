"""The figure of one quantity's grid convergence (``sloshsph converge``): its value against
dx, the Richardson extrapolation to dx = 0 with the fitted curve, and the uncertainty
band of the finest grid (docs/method.md §V11)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..analysis.convergence import GridConvergence

__all__ = ["plot_convergence"]


def plot_convergence(name: str, unit: str, result: GridConvergence, png: str | os.PathLike,
                     labels: Sequence[str] | None = None) -> Path:
    """Draw ``result`` (values on grids ``result.h``) into ``png``; ``labels`` name the
    grids (e.g. "8 per depth") in the order of ``result.h``. With an observed order the
    curve f_ext + (f1 - f_ext)(h/h1)^p through the finest grid is drawn down to dx = 0;
    the band f1 +- U is shaded wherever U is known. Returns the PNG path."""
    h = np.asarray(result.h, dtype=float)
    f = np.asarray(result.values, dtype=float)
    fig = Figure(figsize=(6.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(h, f, "o", color="tab:blue", ms=7, label="measured")
    for i, text in enumerate(labels or []):
        if math.isfinite(f[i]):
            ax.annotate(text, (h[i], f[i]), textcoords="offset points", xytext=(6, 6), fontsize=8)
    f1, u = f[0], result.uncertainty
    if math.isfinite(u) and math.isfinite(f1):
        ax.axhspan(f1 - u, f1 + u, color="tab:orange", alpha=0.2,
                   label=f"finest value ± U (Fs = {result.safety_factor:g})")
    fext, p = result.extrapolated, result.order
    if math.isfinite(fext):
        ax.plot([0.0], [fext], "*", color="tab:red", ms=12, label="Richardson extrapolation")
        if math.isfinite(p) and result.order_observed:
            grid = np.linspace(0.0, h[min(2, h.size - 1)], 200)
            ax.plot(grid, fext + (f1 - fext) * (grid / h[0]) ** p, color="tab:red", lw=1.0,
                    ls="--", label=f"fit, observed order p = {p:.3g}")
    order = (f"p = {p:.3g}" if math.isfinite(p) and result.order_observed else
             f"assumed p = {p:g}" if math.isfinite(p) else "no order")
    ax.set_title(f"{name}: {result.verdict} ({order})", fontsize=10)
    ax.set_xlim(left=0.0, right=1.08 * float(np.max(h)))
    ax.set_xlabel("dx (m)")
    ax.set_ylabel(f"{name} ({unit})" if unit != "1" else name)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(png, dpi=110)
    return png
