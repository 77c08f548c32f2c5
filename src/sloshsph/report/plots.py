"""Plots read from run-folder files (never from solver state).

Figures are drawn on a bare ``matplotlib.figure.Figure`` with the Agg canvas rather than
through pyplot: no display is needed, the global pyplot backend of the user's session is
left alone, and no figure stays registered (and in memory) after the call.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_probes", "plot_snapshots", "group_probes", "new_figure", "time_panels"]


def new_figure(width: float, height: float, **kwargs) -> Figure:
    """A bare Figure on the Agg canvas (no pyplot state)."""
    fig = Figure(figsize=(width, height), **kwargs)
    FigureCanvasAgg(fig)
    return fig


def time_panels(axes, ylabels, t_over_T: np.ndarray, experiment=None, zero_line=True) -> None:
    """Finish stacked panels of records against t/T: ``experiment`` = (t/T, values) drawn
    dashed on the first panel, a zero line (unless ``zero_line`` is False), the label (one
    for all, or one per panel), grid and legend on each, the run's span on the time axis
    (however long the experiment's record)."""
    if experiment is not None:
        axes[0].plot(*experiment, color="k", lw=0.8, ls="--", label="experiment")
    if isinstance(ylabels, str):
        ylabels = [ylabels] * len(axes)
    for ax, ylabel in zip(axes, ylabels):
        if zero_line:
            ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(loc="upper left", fontsize="small")
    axes[-1].set_xlabel("t / T")
    if t_over_T.size > 1:
        axes[-1].set_xlim(t_over_T[0], t_over_T[-1])


def group_probes(probe_x: np.ndarray, tank_length: float | None = None) -> list[list[int]]:
    """Indices of the probes per panel: those in the left half, then the right half.

    The seed's probes come in pairs near each wall (eta1, eta2 at x = 0.01, 0.05 and
    0.95, 0.99 m); the bore arrives at the two walls half a period apart, so each wall's
    pair is easiest to read in its own panel. Without the tank length the split is at
    the middle of the probe range. Empty groups are dropped.
    """
    x = np.asarray(probe_x, dtype=float)
    if x.size == 0:
        return []
    if tank_length is not None and math.isfinite(tank_length) and tank_length > 0:
        middle = 0.5 * tank_length
    else:
        middle = 0.5 * (x.min() + x.max())
    order = np.argsort(x, kind="stable")
    left = [int(i) for i in order if x[i] < middle]
    right = [int(i) for i in order if x[i] >= middle]
    return [group for group in (left, right) if group]


def _finite_positive(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) and value > 0 else None


def plot_probes(
    probes_nc: str | os.PathLike, png: str | os.PathLike, title: str | None = None
) -> Path:
    """Draw probes.nc as eta (mm) against t/T per probe group, tank displacement below.

    Time is in periods of the forcing (attribute ``period``) so runs at different
    frequencies compare directly; without a finite period (still water) it is in s.
    NaN samples (a dry probe) show as gaps. Returns the PNG path.
    """
    with xr.open_dataset(probes_nc) as ds:
        ds = ds.load()
    png = Path(png)

    time = ds["time"].values.astype(float)
    period = _finite_positive(ds.attrs.get("period"))
    if period is not None:
        t_axis, t_label = time / period, "t / T"
    else:
        t_axis, t_label = time, "t (s)"

    probe_x = ds["probe_x"].values.astype(float)
    eta_mm = 1e3 * ds["eta"].transpose("probe_x", "time").values.astype(float)
    groups = group_probes(probe_x, _finite_positive(ds.attrs.get("tank_length")))
    has_tank = "tank_x" in ds

    heights = [3.0] * len(groups) + ([1.3] if has_tank else [])
    fig = Figure(figsize=(9.0, 1.0 + 0.9 * sum(heights)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(heights), 1, sharex=True, squeeze=False, height_ratios=heights)[:, 0]

    for ax, group in zip(axes, groups):
        for i in group:
            ax.plot(t_axis, eta_mm[i], lw=0.9, label=f"x = {probe_x[i]:.3g} m")
        ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
        ax.set_ylabel("η (mm)")
        ax.legend(loc="upper right", fontsize="small", ncols=min(len(group), 4))
        ax.grid(True, lw=0.3, alpha=0.5)
    if has_tank:
        ax = axes[-1]
        ax.plot(t_axis, 1e3 * ds["tank_x"].values.astype(float), color="k", lw=0.9)
        ax.set_ylabel("$x_T$ (mm)")
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[-1].set_xlabel(t_label)
    if time.size == 0:
        axes[0].text(0.5, 0.5, "no samples", transform=axes[0].transAxes, ha="center")

    if title is None:
        case = ds.attrs.get("case") or ""
        title = f"{case}: wave probes" if case else "wave probes"
        depth = _finite_positive(ds.attrs.get("fill_depth"))
        if depth is not None:
            title += f" (H = {depth:g} m)"
    fig.suptitle(title)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=120)
    return png


def plot_snapshots(
    particles_nc: str | os.PathLike,
    png: str | os.PathLike,
    times: list[float] | None = None,
    title: str | None = None,
    ylim: float | None = None,
) -> Path:
    """Free-surface snapshots: particles coloured by pressure at a few times (stacked).

    ``times`` (s) default to four evenly spaced snapshots of the last stored period;
    the nearest stored snapshot is drawn. Pressure in kPa with one colour scale for all.
    """
    with xr.open_dataset(particles_nc) as ds:
        ds = ds.load()
    tt = ds.time.values
    if times is None:
        period = _finite_positive(ds.attrs.get("period"))
        start = tt[-1] - period if period else tt[0]
        times = list(np.linspace(max(start, tt[0]), tt[-1], 4))
    idx = [int(np.argmin(np.abs(tt - t))) for t in times]
    pmax = max(float(np.nanmax(ds.p.values[idx])), 1.0) / 1e3
    fig = Figure(figsize=(9, 1.6 * len(idx) + 0.6), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(idx), 1, sharex=True, squeeze=False)[:, 0]
    period = _finite_positive(ds.attrs.get("period"))
    for ax, k in zip(axes, idx):
        sc = ax.scatter(ds.x.values[k], ds.y.values[k], c=ds.p.values[k] / 1e3, s=1.5,
                        cmap="viridis", vmin=0.0, vmax=pmax, linewidths=0)
        label = f"t = {tt[k]:.3f} s" + (f" (t/T = {tt[k] / period:.2f})" if period else "")
        ax.set_title(label, fontsize=8, loc="left")
        ax.set_aspect("equal")
        ax.set_ylabel("y (m)")
        if ylim:
            ax.set_ylim(0, ylim)
    axes[-1].set_xlabel("x (m from the left wall)")
    fig.colorbar(sc, ax=list(axes), label="p (kPa)", shrink=0.8)
    if title:
        fig.suptitle(title)
    png = Path(png)
    fig.savefig(png)
    return png
