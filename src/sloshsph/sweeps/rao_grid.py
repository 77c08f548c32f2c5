"""The occurrence diagram over a grid: ``sloshsph rao --depth-ratios ... --ratios ...``.

One sweep over two keys, ``tank.fill_depth`` (slowest) and ``motion.frequency_ratio``, on
the C47 tank with A = amplitude_ratio L, so every point of the (H/L, omega/omega1) plane is
an ordinary sweep member: its own run folder named from its values
(``fill_depth-0.03_frequency_ratio-0.8``), a row of summary.csv, the regime of
``analysis.classify_regime``, reruns that skip finished members. Why one sweep and not one
``rao`` per depth: the diagram needs every point classified by the same rule and read from
the same table, and the sweep machinery already gives that, with dask, resumption and the
table; a grid is only its Cartesian product.

The plots read only the rows (as in summary.csv):

* ``occurrence.png``: ``rao.plot_occurrence`` (every point by regime over
  ``theory.bore_band``), with markers sized to the grid;
* ``rao.png``: the response curve at each depth (mean maximum at 5 cm over H against
  omega/omega1), coloured by H/L, beside each depth's linear theory (:func:`plot_rao_grid`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from ..analysis import PROBE_X
from ..config import load_config
from ..errors import ConfigError
from .definition import Sweep, make_sweep
from .rao import (RAO_BASE, RAO_DEFAULTS, RAO_RATIOS, _REGIME_STYLE, _groups, _linear_curve,
                  _number, _regime, _save, parse_ratios)

__all__ = ["DEPTH_KEY", "grid_marker_size", "plot_rao_grid", "rao_grid_sweep"]

DEPTH_KEY = "tank.fill_depth"
"""The varied depth key: fill depths in m, H/L times the base's tank length."""


def rao_grid_sweep(depth_ratios: Sequence[float], amplitude_ratio: float = 0.03,
                   ratios: Sequence[float] | None = None,
                   overrides: Mapping[str, Any] | None = None,
                   out: str | os.PathLike | None = None) -> Sweep:
    """The sweep of ``sloshsph rao --depth-ratios``: H/L over ``depth_ratios`` times
    omega/omega1 over ``ratios`` (default RAO_RATIOS), A = amplitude_ratio L, the members'
    defaults of RAO_DEFAULTS (``overrides`` replace them). ``tank.fill_depth`` cannot be
    among the overrides: it is varied. Default folder: ``sweeps/rao-h<first>-<last>x<n>-a<A/L>``.
    """
    if not (math.isfinite(amplitude_ratio) and amplitude_ratio > 0):
        raise ConfigError(f"must be positive, got {amplitude_ratio!r}", key="--amplitude-ratio")
    depth_ratios = [float(d) for d in depth_ratios]
    if not depth_ratios:
        raise ConfigError("needs at least one value", key="--depth-ratios")
    user = dict(overrides or {})
    if DEPTH_KEY in user:
        raise ConfigError("is varied by --depth-ratios; give one or the other", key=DEPTH_KEY)
    length = load_config(RAO_BASE, user).tank.length
    name = (f"rao-h{depth_ratios[0]:g}-{depth_ratios[-1]:g}x{len(depth_ratios)}"
            f"-a{amplitude_ratio:g}")
    fixed = {"name": name, **RAO_DEFAULTS, "motion.amplitude": amplitude_ratio * length, **user}
    ratios = list(ratios) if ratios is not None else parse_ratios(RAO_RATIOS)
    # rounded so that folder names read fill_depth-0.06, not 0.060000000000000005
    depths = [round(d * length, 10) for d in depth_ratios]
    return make_sweep(RAO_BASE, {DEPTH_KEY: depths, "motion.frequency_ratio": ratios}, fixed,
                      out=out if out is not None else Path("sweeps") / name)


def grid_marker_size(rows: Sequence[Mapping[str, Any]], default: float = 8.0) -> float:
    """Marker size (points) for the occurrence diagram: 8 for a few members, smaller as the
    number of frequency ratios per depth grows, so that 41 ratios do not overlap."""
    per_depth = max((len(m) for m in _groups(rows).values()), default=1)
    return float(min(default, max(3.0, 200.0 / max(per_depth, 1))))


def plot_rao_grid(rows: Sequence[Mapping[str, Any]], png: str | os.PathLike,
                  probe_x: float = PROBE_X, model: str = "SPH") -> Path:
    """Response curves at every depth of the rows: mean maximum eta at ``probe_x`` over H
    against omega/omega1, one colour per H/L (colour bar), each depth's linear theory
    dashed in the same colour, markers by regime. Rows as for ``rao.plot_rao``; failed
    members are left out. Returns the PNG path."""
    column = f"eta_max_mean_x{probe_x:g}"
    groups = sorted(_groups(rows).items())
    depths = [h for (h, _, _), _ in groups if math.isfinite(h)]
    norm = Normalize(vmin=min(depths, default=0.0), vmax=max(max(depths, default=1.0),
                                                            min(depths, default=0.0) + 1e-9))
    cmap = colormaps["viridis"]
    fig = Figure(figsize=(8.0, 5.0))
    ax = fig.add_subplot(1, 1, 1)
    finite_ratios = [r for r in (_number(m.get("frequency_ratio")) for m in rows)
                     if math.isfinite(r)]
    lo, hi = min(finite_ratios + [0.8]) - 0.05, max(finite_ratios + [1.8]) + 0.05
    grid = np.linspace(lo, hi, 401)
    top = 1.0
    seen: set[str] = set()
    for (h_l, a_l, length), members in groups:
        if not (math.isfinite(h_l) and h_l > 0 and math.isfinite(a_l) and math.isfinite(length)):
            continue
        colour = cmap(norm(h_l))
        ax.plot(grid, _linear_curve(h_l, a_l, length, grid, probe_x), color=colour, lw=0.7,
                ls="--", alpha=0.7)
        done = sorted((m for m in members if m.get("status") == "completed"),
                      key=lambda m: _number(m.get("frequency_ratio")))
        if not done:
            continue
        x = np.array([_number(m.get("frequency_ratio")) for m in done])
        y = np.array([_number(m.get(column)) for m in done]) / (h_l * length)
        ax.plot(x, y, color=colour, lw=1.2)
        finite = y[np.isfinite(y)]
        if finite.size:
            top = max(top, float(finite.max()))
        for regime, style in _REGIME_STYLE.items():
            pick = [i for i, m in enumerate(done) if _regime(m) == regime]
            if pick:
                label = None if regime in seen else f"{model}: {regime}"
                seen.add(regime)
                ax.plot(x[pick], y[pick], ls="none", ms=4, marker=style["marker"],
                        mfc="none", mec=style["color"], label=label)
    ax.plot([], [], color="0.4", ls="--", lw=0.7, label="linear theory (each H/L)")
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="H/L")
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, 1.3 * top)
    ax.set_xlabel(r"$\omega/\omega_1$")
    ax.set_ylabel(rf"mean max $\eta$ at x = {probe_x * 100:g} cm, $/H$")
    ax.set_title(f"{model}: response curves per fill depth")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return _save(fig, png)
