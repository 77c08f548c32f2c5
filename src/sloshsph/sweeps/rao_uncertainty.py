"""The response curve with error bars: ``sloshsph rao --ppd 6,9`` (issue 12, point 3).

One resolution gives a curve whose points may move by more than their differences when
the particles are refined; near resonance and across the bore band that decides what the
curve says. So the rao sweep gets ``numerics.particles_per_depth`` as a second varied key
(members ``frequency_ratio-1.0_particles_per_depth-6``, ...; an ordinary sweep, so finished
members are reused), and for each point of the curve the mean maximum at the curve's probe
over the resolutions is judged by ``analysis.convergence.grid_convergence``, the rule of
``sloshsph converge`` (two grids: the GCI with the assumed order 1 and the factor of safety
3; three: R, the observed order and its band). The folder then receives

* ``rao_uncertainty.csv``: one row per point: its position, the value at each resolution,
  the verdict, the band U (m, about the finest value), the regime at each resolution and
  the regime, or ``undecided`` where the resolutions disagree;
* ``rao.png``: the finest value with the error bar +/- U, oscillating and diverging points
  marked, the coarser values as faint markers, and linear theory;
* ``occurrence.png``: a point's regime only where it is the same at every resolution, and
  the ``undecided`` marker where it changes.

Everything after the run reads only the sweep table (rows as in summary.csv), like the
single-resolution plots of ``rao``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..analysis import PROBE_X
from ..analysis.convergence import grid_convergence
from ..errors import ConfigError
from ..schemes import PARTICLES, family
from .converge import PPD_KEY, _check_ppd
from .definition import Sweep, make_sweep
from .rao import _REGIME_STYLE, _groups, _linear_curve, _number, _regime, _save, plot_occurrence
from .tables import write_rows_csv

__all__ = ["RAO_UNCERTAINTY_CSV", "UNDECIDED", "plot_rao_uncertainty", "reduce_resolutions",
           "with_resolutions", "write_rao_uncertainty"]

RAO_UNCERTAINTY_CSV = "rao_uncertainty.csv"
UNDECIDED = "undecided"
"""The regime of a point whose members do not all show the same regime."""

_FLAGGED = {"oscillating": "osc.", "diverging": "div."}
"""Verdicts marked beside a point: the band is a rough one (oscillating) or none (diverging)."""


def with_resolutions(sweep: Sweep, ppd: Sequence[int],
                     overrides: Mapping[str, Any] | None = None) -> Sweep:
    """``sweep`` (a rao sweep) with ``numerics.particles_per_depth`` varied over ``ppd`` as
    well, into the same folder; the other varied keys keep their order, so the members are
    named ``<...>_particles_per_depth-<N>``. ``overrides`` (the command's ``--set``) must
    not fix the resolution, and the scheme must be a particle one (the depth-averaged
    schemes resolve with ``numerics.cells``, not particles)."""
    ppd = _check_ppd(ppd)
    for key in (PPD_KEY, "numerics.dx"):
        if key in (overrides or {}):
            raise ConfigError("fixes the resolution that --ppd varies; give the values with "
                              "--ppd", key=key)
    scheme = sweep.members[0].config.numerics.scheme if sweep.members else "csph"
    if family(scheme) != PARTICLES:
        raise ConfigError(f"varies particles per depth, but numerics.scheme = {scheme!r} is "
                          "depth-averaged (its resolution is numerics.cells)", key="--ppd")
    fixed = {k: v for k, v in sweep.set.items() if k != PPD_KEY}
    return make_sweep(sweep.base, {**sweep.vary, PPD_KEY: list(ppd)}, fixed, out=sweep.out,
                      source=sweep.source)


# ------------------------------------------------------------------ the reduction


def _ppd(row: Mapping[str, Any]) -> int | None:
    value = row.get(PPD_KEY)
    try:
        return int(value)
    except (TypeError, ValueError):
        return None


def _point_regime(regimes: Sequence[str]) -> str:
    """The point's regime: the members' common one; ``failed`` if one did not complete
    (nothing can be decided there); else ``undecided``."""
    if "failed" in regimes:
        return "failed"
    return regimes[0] if len(set(regimes)) == 1 else UNDECIDED


def reduce_resolutions(rows: Sequence[Mapping[str, Any]], probe_x: float = PROBE_X,
                       assumed_order: float = 1.0) -> list[dict[str, Any]]:
    """One row per point of the curve (H/L, A/L, L, omega/omega1) from the sweep table's
    rows, one per resolution (``numerics.particles_per_depth``, as summary.csv holds it).

    The mean maximum ``eta_max_mean_x<probe_x>`` (m) of the members goes through
    ``grid_convergence`` against dx = H/ppd: ``verdict``, ``uncertainty`` (U, m, the band
    about the finest value), ``gci``, ``order``, ``extrapolated``; then ``value_ppd<N>``
    and ``regime_ppd<N>`` per resolution and ``regime`` (``_point_regime``). A failed
    member's value is NaN, so its point's verdict is ``undefined``; a point with a single
    resolution gets ``undefined`` too. Points in the order of the rows' first appearance.
    """
    column = f"eta_max_mean_x{probe_x:g}"
    points: dict[tuple[float, ...], list[Mapping[str, Any]]] = {}
    for row in rows:
        key = tuple(round(_number(row.get(k)), 9) for k in
                    ("depth_ratio", "amplitude_ratio", "tank_length", "frequency_ratio"))
        points.setdefault(key, []).append(row)
    reduced = []
    for (h_l, a_l, length, ratio), members in points.items():
        members = sorted((m for m in members if _ppd(m) is not None), key=_ppd)
        ppd = [_ppd(m) for m in members]
        values = [_number(m.get(column)) if m.get("status") == "completed" else math.nan
                  for m in members]
        regimes = [_regime(m) for m in members]
        out: dict[str, Any] = {"depth_ratio": h_l, "amplitude_ratio": a_l, "tank_length": length,
                               "frequency_ratio": ratio, "finest_ppd": ppd[-1] if ppd else None}
        out.update({f"value_ppd{p}": v for p, v in zip(ppd, values)})
        if len(set(ppd)) >= 2 and len(set(ppd)) == len(ppd):
            g = grid_convergence([h_l * length / p for p in ppd], values, assumed_order)
            out.update(verdict=g.verdict, uncertainty=g.uncertainty, gci=g.gci, order=g.order,
                       extrapolated=g.extrapolated)
        else:
            out.update(verdict="undefined", uncertainty=math.nan, gci=math.nan, order=math.nan,
                       extrapolated=math.nan)
        out.update({f"regime_ppd{p}": r for p, r in zip(ppd, regimes)})
        regime = _point_regime(regimes) if regimes else "failed"
        out.update(regime=regime, status="failed" if regime == "failed" else "completed")
        reduced.append(out)
    return reduced


# ----------------------------------------------------------------------- the plot


def plot_rao_uncertainty(points: Sequence[Mapping[str, Any]], png: str | os.PathLike,
                         probe_x: float = PROBE_X, model: str = "SPH") -> Path:
    """rao.png with error bars: per point (``reduce_resolutions``) the finest value over H
    with +/- U over H, marked by the point's regime; "osc."/"div." beside the oscillating
    and diverging points; the coarser resolutions' values as faint markers; linear theory
    as in ``plot_rao``. Returns the PNG path."""
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    ratios = [r for r in (_number(p.get("frequency_ratio")) for p in points) if math.isfinite(r)]
    lo, hi = min(ratios + [0.8]) - 0.05, max(ratios + [1.8]) + 0.05
    grid = np.linspace(lo, hi, 601)
    all_ppd = sorted({int(k[len("value_ppd"):]) for p in points for k in p
                      if k.startswith("value_ppd")})
    faint = {n: dict(marker="os^Dv"[i % 5], color="0.55", alpha=0.5, ms=4)
             for i, n in enumerate(all_ppd[:-1])}
    labelled: set[str] = set()
    top = 0.0
    for (h_l, a_l, length), group in _groups(points).items():
        if math.isfinite(h_l * a_l * length) and h_l > 0:
            ax.plot(grid, _linear_curve(h_l, a_l, length, grid, probe_x), color="0.4", lw=1.0,
                    ls="--", label=f"linear theory, H/L = {h_l:g}, A/L = {a_l:g}")
        depth = h_l * length
        group = sorted(group, key=lambda p: _number(p.get("frequency_ratio")))
        x = np.array([_number(p.get("frequency_ratio")) for p in group])
        y = np.array([_number(p.get(f"value_ppd{p.get('finest_ppd')}")) for p in group]) / depth
        band = np.array([_number(p.get("uncertainty")) for p in group]) / depth
        ax.plot(x, y, color="0.2", lw=0.8)
        for n, style in faint.items():
            yc = np.array([_number(p.get(f"value_ppd{n}")) for p in group]) / depth
            label = None if f"ppd{n}" in labelled else f"{n} per depth"
            labelled.add(f"ppd{n}")
            ax.plot(x, yc, ls="none", label=label, **style)
            top = max([top] + [v for v in yc if math.isfinite(v)])
        ok = np.isfinite(y) & np.isfinite(band)
        if ok.any():
            label = None if "band" in labelled else f"{all_ppd[-1]} per depth, ± U (GCI band)"
            labelled.add("band")
            ax.errorbar(x[ok], y[ok], yerr=band[ok], fmt="none", ecolor="0.2", elinewidth=1.0,
                        capsize=3, label=label)
            top = max(top, float(np.max(y[ok] + band[ok])))
        for i, p in enumerate(group):
            if not math.isfinite(y[i]):
                continue
            top = max(top, float(y[i]))
            regime = p.get("regime") if p.get("regime") in _REGIME_STYLE else "unknown"
            label = None if regime in labelled else f"{model}: {regime}"
            labelled.add(regime)
            ax.plot([x[i]], [y[i]], ls="none", ms=7, label=label, **_REGIME_STYLE[regime])
            flag = _FLAGGED.get(str(p.get("verdict")))
            if flag:
                ax.annotate(flag, (x[i], y[i]), textcoords="offset points", xytext=(5, 5),
                            fontsize=7, color="tab:red")
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, max(1.0, 1.3 * top))
    ax.set_xlabel(r"$\omega/\omega_1$")
    ax.set_ylabel(rf"mean max $\eta$ at x = {probe_x * 100:g} cm, $/H$")
    ax.set_title("Response to sway, with the resolution's uncertainty "
                 "(osc./div.: oscillating/diverging)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return _save(fig, png)


def write_rao_uncertainty(rows: Sequence[Mapping[str, Any]], out: str | os.PathLike,
                          probe_x: float = PROBE_X, model: str = "SPH",
                          assumed_order: float = 1.0) -> dict[str, Path]:
    """``reduce_resolutions`` of the sweep table ``rows``, written into ``out`` as
    rao_uncertainty.csv, rao.png and occurrence.png (the latter by ``plot_occurrence``,
    from the points, so a point shows its regime only where the resolutions agree).
    Returns the three paths by name."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    points = reduce_resolutions(rows, probe_x, assumed_order)
    write_rows_csv(out / RAO_UNCERTAINTY_CSV, points)
    return {"csv": out / RAO_UNCERTAINTY_CSV,
            "rao": plot_rao_uncertainty(points, out / "rao.png", probe_x, model),
            "occurrence": plot_occurrence(points, out / "occurrence.png", model)}
