"""Report figures of the wall records: the pressure sensors (pressure.nc) and the wall
loads (loads.nc), against t/T like the probes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.runhandle import RunHandle
from .plots import new_figure, time_panels

__all__ = ["loads_figure", "pressure_figure"]

#: most sensors drawn, one panel each (the file holds them all)
MAX_SENSOR_PANELS = 8


def pressure_figure(handle: RunHandle, params: dict, png: Path, experiment=None) -> Path:
    """Gauge pressure (kPa) of each sensor against t/T, one panel per sensor; an
    experiment's pressure record drawn dashed on the first sensor's panel."""
    ds = handle.pressure
    T = params["period"]
    t = ds["time"].values.astype(float) / T
    px, py = ds["point_x"].values.astype(float), ds["point_y"].values.astype(float)
    p = ds["p"].transpose("point", "time").values.astype(float) / 1e3
    n = min(px.size, MAX_SENSOR_PANELS)
    fig = new_figure(9.0, 1.2 + 1.9 * n, layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for k, ax in enumerate(axes):
        ax.plot(t, p[k], lw=0.8, label=f"sensor {k} at x = {px[k]:.4g} m, y = {py[k]:.4g} m")
    time_panels(axes, "p (kPa)", t, None if experiment is None else
                (experiment["t_over_T"], experiment["p"] / 1e3))
    more = f" (first {n} of {px.size})" if px.size > n else ""
    fig.suptitle(f"{params['case']}: wall pressure, gauge{more}")
    fig.savefig(png, dpi=110)
    return png


def loads_figure(handle: RunHandle, params: dict, png: Path) -> Path:
    """Force (N/m) and moment (N m/m) of the liquid on the tank against t/T."""
    ds = handle.loads
    T = params["period"]
    t = ds["time"].values.astype(float) / T
    x0, y0 = float(ds.attrs.get("moment_x", np.nan)), float(ds.attrs.get("moment_y", np.nan))
    fig = new_figure(9.0, 6.5, layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    labels = ("$F_x$ (N/m)", "$F_y$ (N/m)", "M (N·m/m)")
    for ax, name, label in zip(axes, ("fx", "fy", "moment"), labels):
        ax.plot(t, ds[name].values.astype(float), lw=0.8, color="k", label=label)
    time_panels(axes, labels, t, zero_line=False)  # F_y sits near minus the weight
    fig.suptitle(f"{params['case']}: force of the liquid on the tank (tank axes) and its moment "
                 f"about ({x0:.3g}, {y0:.3g}) m, counter-clockwise positive")
    fig.savefig(png, dpi=110)
    return png
