"""``sloshsph report RUN``: figures, bore metrics and one self-contained HTML page per run.

``write_report(run)`` reads only the run folder (``open_run``) and writes ``RUN/report/``:

- ``probes.png``: eta_1, eta_2 (1 cm and 5 cm from each wall) against t/T, an experiment's
  record overlaid when given;
- ``snapshots.png``: particles coloured by pressure at phases of the last period;
- ``spacetime.png``: eta(x, t)/H over the last periods, tracked bore fronts and lines of
  celerity sqrt(gH) and 2 sqrt(gH);
- ``maxima.png``: per-period maxima at every probe (is the response steady?);
- ``pressure.png``, ``loads.png``: the wall-pressure sensors (an experiment's pressure
  record overlaid when given) and the wall loads, when the run recorded them;
- ``animation.gif``: the free surface in the laboratory frame over the last period, the
  tank outline following its displacement tank_x(t);
- ``metrics.json``: ``sloshsph.analysis.run_metrics``;
- ``index.html``: all of the above, images embedded as base64 data URIs and the style
  inline, so the page opens offline and can be mailed on its own.

Figures use bare ``Figure`` objects on the Agg canvas (no pyplot state, no display).
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.animation import PillowWriter

from ..analysis import period_windows, run_metrics, run_parameters
from ..errors import ExperimentError
from ..io.runhandle import RunHandle, open_run
from .experiment import load_experiment
from .plots import group_probes, new_figure, plot_snapshots, time_panels
from .walls import loads_figure, pressure_figure

__all__ = ["write_report"]

#: Phases (fractions of the period) of the snapshot figure, within the last period.
SNAPSHOT_PHASES = (0.0, 0.2, 0.4, 0.6, 0.8)
#: Most frames of the GIF; its frames are spread evenly over the animated stretch.
GIF_FRAMES = 36


# ------------------------------------------------------------------------------ figures


def _probes_figure(handle: RunHandle, params: dict, png: Path, experiment=None) -> Path:
    ds = handle.probes
    T, L = params["period"], params["tank_length"]
    t = ds["time"].values.astype(float) / T
    probe_x = ds["probe_x"].values.astype(float)
    eta = 1e3 * ds["eta"].transpose("probe_x", "time").values.astype(float)
    groups = group_probes(probe_x, L)
    fig = new_figure(9.0, 1.2 + 2.4 * len(groups), layout="constrained")
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, group in zip(axes, groups):
        # eta_1 is the probe nearer the wall, eta_2 the other (the paper's names).
        left = probe_x[group[0]] < 0.5 * L
        ordered = sorted(group, key=lambda i: probe_x[i] if left else L - probe_x[i])
        for k, i in enumerate(ordered):
            d = probe_x[i] if left else L - probe_x[i]
            ax.plot(t, eta[i], lw=0.9, label=f"η{k + 1}: {100 * d:.3g} cm from the "
                    f"{'left' if left else 'right'} wall")
    time_panels(axes, "η (mm)", t, None if experiment is None else
                (experiment["t_over_T"], 1e3 * experiment["eta"]))
    fig.suptitle(f"{params['case']}: wave probes (H = {params['fill_depth']:g} m, "
                 f"T = {T:.4g} s)")
    fig.savefig(png, dpi=110)
    return png


def _snapshots_figure(handle: RunHandle, params: dict, png: Path) -> Path:
    parts = handle.particles
    tt = parts["time"].values.astype(float)
    T = params["period"]
    n_complete = len(period_windows(tt, T))  # periods ending inside the record
    if n_complete >= 1:
        times = [(n_complete - 1 + f) * T for f in SNAPSHOT_PHASES]
    else:
        times = list(np.linspace(tt[0], tt[-1], len(SNAPSHOT_PHASES)))
    idx = [int(np.argmin(np.abs(tt - s))) for s in times]
    top = float(np.nanmax(parts["y"].values[idx]))
    ylim = min(max(1.15 * top, 2.0 * params["fill_depth"]), params["tank_height"])
    plot_snapshots(handle.file("particles.nc"), png, times=times, ylim=ylim,
                   title=f"{params['case']}: free surface over the last period, coloured by pressure")
    return png


def _spacetime_figure(handle: RunHandle, params: dict, metrics: dict, png: Path) -> Path:
    surf = handle.surface
    T, H, L, c = params["period"], params["fill_depth"], params["tank_length"], metrics["sqrt_gH_m_s"]
    ts = surf["time"].values.astype(float)
    xs = surf["x"].values.astype(float)
    es = surf["eta"].transpose("time", "x").values.astype(float) / H
    window = (metrics.get("celerity") or {}).get("window_s") or [ts[0], ts[-1]]
    sel = (ts >= window[0]) & (ts <= window[1])
    ts, es = ts[sel], es[sel]
    fig = new_figure(7.0, 6.5, layout="constrained")
    ax = fig.subplots()
    limit = max(float(np.nanmax(np.abs(es))) if np.any(np.isfinite(es)) else 1.0, 1e-6)
    mesh = ax.pcolormesh(xs, ts / T, es, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="nearest")
    fig.colorbar(mesh, ax=ax, label="η / H")
    fronts = (metrics.get("celerity") or {}).get("fronts") or []
    anchors = [(f["x_start_m"], f["t_start_s"], f["direction"]) for f in fronts]
    if not anchors and ts.size:  # no tracked front: start the reference lines at the walls
        anchors = [(0.0, ts[0], +1), (L, ts[0] + 0.5 * T, -1)]
    for n, (x0, t0, d) in enumerate(anchors):
        for factor, style in ((1.0, "--"), (2.0, ":")):
            x_end = L if d > 0 else 0.0
            t_end = t0 + abs(x_end - x0) / (factor * c)
            ax.plot([x0, x_end], [t0 / T, t_end / T], color="k", ls=style, lw=1.2,
                    label=(f"{factor:g}√(gH)" if factor != 1 else "√(gH)") if n == 0 else None)
    for n, f in enumerate(fronts):
        fx = [f["x_start_m"], f["x_end_m"]]
        ft = [f["t_start_s"] / T, f["t_end_s"] / T]
        ax.plot(fx, ft, color="orange", lw=2.0, alpha=0.9,
                label="tracked front (fit)" if n == 0 else None)
    ax.set_xlim(xs[0], xs[-1])
    if ts.size:
        ax.set_ylim(ts[0] / T, ts[-1] / T)
    ax.set_xlabel("x (m from the left wall)")
    ax.set_ylabel("t / T")
    ax.legend(loc="upper center", fontsize="small", ncols=3, framealpha=0.9)
    ax.set_title(f"{params['case']}: wave height in the time-space plane (√(gH) = {c:.3g} m/s)")
    fig.savefig(png, dpi=110)
    return png


def _maxima_figure(metrics: dict, params: dict, png: Path) -> Path:
    fig = new_figure(7.0, 3.6, layout="constrained")
    ax = fig.subplots()
    for probe in metrics["probes"]:
        values = [np.nan if v is None else v for v in probe["period_maxima_over_H"]]
        k = np.arange(len(values))
        label = f"x = {probe['x_m']:.3g} m"
        if probe["steady_start_period"] is not None:
            label += f" (steady from period {probe['steady_start_period']})"
        ax.plot(k, values, marker="o", lw=1.0, label=label)
    ax.set_xlabel("period k (window ending at the probe's k-th quiet phase)")
    ax.set_ylabel("max η / H")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(fontsize="small")
    ax.set_title(f"{params['case']}: per-period maxima")
    fig.savefig(png, dpi=110)
    return png


def _animation(handle: RunHandle, params: dict, gif: Path, frames: int = GIF_FRAMES) -> Path:
    parts = handle.particles
    probes = handle.probes
    tt = parts["time"].values.astype(float)
    T, L = params["period"], params["tank_length"]
    start = max(tt[0], tt[-1] - T)
    chosen = np.flatnonzero(tt >= start - 1e-9)
    if chosen.size > frames:
        chosen = chosen[np.round(np.linspace(0, chosen.size - 1, frames)).astype(int)]
    tank_x = np.interp(tt[chosen], probes["time"].values.astype(float),
                       probes["tank_x"].values.astype(float)) if "tank_x" in probes else \
        np.zeros(chosen.size)
    px = parts["x"].values[chosen]
    py = parts["y"].values[chosen]
    pp = parts["p"].values[chosen] / 1e3
    top = min(max(1.15 * float(np.nanmax(py)), 2.0 * params["fill_depth"]), params["tank_height"])
    swing = float(np.nanmax(np.abs(tank_x))) if tank_x.size else 0.0
    pmax = max(float(np.nanmax(pp)), 1e-3)
    # Vertical scale exaggerated twice: a shallow layer is otherwise a few pixels high.
    exaggeration = 2.0
    width = L + 2 * swing + 0.04
    fig = new_figure(10.0, 1.3 + 0.9 * 10.0 * exaggeration * (top + 0.005) / width)
    ax = fig.add_axes((0.07, 0.22, 0.9, 0.66))
    ax.set_xlim(-swing - 0.02, L + swing + 0.02)
    ax.set_ylim(-0.005, top)
    ax.set_aspect(exaggeration)
    ax.set_xlabel("x (m, laboratory frame)")
    ax.set_ylabel(f"y (m, ×{exaggeration:g})")
    scat = ax.scatter(px[0] + tank_x[0], py[0], c=pp[0], s=3.0, cmap="viridis", vmin=0.0,
                      vmax=pmax, linewidths=0)
    (outline,) = ax.plot([], [], color="k", lw=2.0)
    label = ax.set_title("", fontsize=9, loc="left")
    # Frame rate: play the period in about its real duration, 4-20 frames per second.
    fps = float(np.clip(chosen.size / max(tt[chosen[-1]] - tt[chosen[0]], 1e-9), 4.0, 20.0))
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(gif), dpi=80):
        for n in range(chosen.size):
            xt = tank_x[n]
            scat.set_offsets(np.column_stack([px[n] + xt, py[n]]))
            scat.set_array(pp[n])
            outline.set_data([xt, xt, xt + L, xt + L], [top, 0.0, 0.0, top])
            label.set_text(f"{params['case']}: t/T = {tt[chosen[n]] / T:.2f}, "
                           f"tank displacement {1e3 * xt:+.1f} mm; colour: p (0-{pmax:.2g} kPa)")
            writer.grab_frame()
    return gif


# --------------------------------------------------------------------------------- HTML

_STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 70em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; } img { max-width: 100%; } .note { color: #666; font-size: 0.9em; }
figure { margin: 0.8em 0; } figcaption { font-size: 0.9em; color: #444; }
"""


def _fmt(value, digits=3) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if math.isfinite(value) else "–"
    if isinstance(value, (list, tuple)):
        return ", ".join(_fmt(v, digits) for v in value) if value else "–"
    return html.escape(str(value))


def _discretisation(cfg: dict, derived: dict) -> list[list]:
    """The report's rows about the discretisation: particles (dx, count) or, for a
    depth-averaged scheme (docs/method.md §D), its cells."""
    scheme = cfg.get("numerics", {}).get("scheme", "csph")
    if "n_cells" in derived:
        return [["scheme", scheme], ["cells", derived.get("n_cells")],
                ["cell width (m)", derived.get("cell_width")]]
    return [["scheme", scheme], ["dx (m)", derived.get("dx")],
            ["particles", derived.get("n_fluid")]]


def _table(header: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _embed(path: Path, caption: str) -> str:
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img src="data:{mime};base64,{data}" alt="{html.escape(path.name)}">'
            f'<figcaption>{html.escape(caption)} (<a href="{html.escape(path.name)}">'
            f'{html.escape(path.name)}</a>)</figcaption></figure>')


def _metrics_html(m: dict) -> str:
    parts = []
    rows = [[p["x_m"], p["wall"], p["period_maxima_over_H"], p["mean_max_over_H"],
             p["mean_max_periods"], p["steady"], p["peaks_per_period"], p["peaks_mode"]]
            for p in m["probes"]]
    parts.append("<h3>Probes</h3>" + _table(
        ["x (m)", "wall", "max η/H per period", "mean max η/H", "periods averaged", "steady",
         "peaks per period", "peaks (mode)"], rows))
    cel = m.get("celerity")
    if cel is None:
        parts.append("<p class='note'>No surface.nc: no bore celerity.</p>")
    else:
        rows = [[f["direction"], f["t_start_s"] / m["period_s"], f["t_end_s"] / m["period_s"],
                 f["x_start_m"], f["x_end_m"], f["c_over_sqrt_gH"], f["c_first_half_over_sqrt_gH"],
                 f["c_second_half_over_sqrt_gH"]] for f in cel["fronts"]]
        parts.append(f"<h3>Bore celerity</h3><p>c = {_fmt(cel['c_m_s'])} m/s, "
                     f"c/√(gH) = <b>{_fmt(cel['c_over_sqrt_gH'])}</b> (median over "
                     f"{len(cel['fronts'])} tracked fronts)</p>")
        if rows:
            parts.append(_table(["direction", "t/T start", "t/T end", "x start (m)", "x end (m)",
                                 "c/√(gH)", "first half", "second half"], rows))
    br = m.get("breaking")
    if br is None:
        parts.append("<p class='note'>No particles.nc: no breaking detection.</p>")
    else:
        parts.append("<h3>Breaking (overturning surface in the particle snapshots)</h3>" + _table(
            ["forcing period", "breaking", "share of snapshots"],
            [[k, b, f] for k, (b, f) in enumerate(zip(br["per_period"], br["fraction_per_period"]))]))
    rows = [[wall, r["probe_x_m"], r["max_over_H"], r["delay_over_T"], r["mean_delay_over_T"]]
            for wall, r in m["runup"].items()]
    parts.append("<h3>Wall run-up</h3>" + _table(
        ["wall", "probe x (m)", "max η/H per period", "impact → max delay / T", "mean delay / T"],
        rows))
    return "\n".join(parts)


def _run_parameters(handle: RunHandle) -> dict[str, Any]:
    params = run_parameters(handle)
    period = params["period"]
    if not (math.isfinite(period) and period > 0):
        raise FileNotFoundError(f"run folder {str(handle.path)!r}: probes.nc has no forcing period")
    return params


def _experiments(paths, handle: RunHandle, period: float) -> dict[str, tuple[dict, str]]:
    """The experiment records by kind ("wave", "pressure"): (record, file name). At most one
    of each; a pressure record needs the run's pressure.nc."""
    if paths is None:
        return {}
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    found: dict[str, tuple[dict, str]] = {}
    for path in paths:
        record = load_experiment(path, period)
        kind = record["kind"]
        if kind in found:
            raise ExperimentError(f"experiment files {found[kind][1]!r} and {Path(path).name!r} "
                                  f"are both {kind} records; give at most one of each")
        if kind == "pressure" and not (handle.path / "pressure.nc").is_file():
            raise ExperimentError(f"experiment file {str(path)!r} is a pressure record but run "
                                  f"folder {str(handle.path)!r} has no pressure.nc to compare "
                                  "it with (no [pressure] sensors)")
        found[kind] = (record, Path(path).name)
    return found


def write_report(run_path: str | os.PathLike, experiment_csv=None) -> Path:
    """Write ``RUN/report/`` (figures, metrics.json, index.html); returns that folder.

    ``experiment_csv``: one path or a list of paths of experiment records
    (``load_experiment`` describes the format), at most one wave record, overlaid on the
    left wall's probes, and one pressure record, overlaid on the first pressure sensor.
    Raises FileNotFoundError if ``run_path`` is not a run folder (or lacks probes.nc) and
    ExperimentError for a bad CSV, both before anything is written. Figures that need
    surface.nc, particles.nc, pressure.nc or loads.nc are left out (with a note in the page
    for the first two) when the run wrote none.
    """
    handle = open_run(run_path)
    handle.file("probes.nc")
    params = _run_parameters(handle)
    experiments = _experiments(experiment_csv, handle, params["period"])
    wave, wave_name = experiments.get("wave", (None, ""))
    pressure, pressure_name = experiments.get("pressure", (None, ""))

    out = handle.path / "report"
    out.mkdir(exist_ok=True)
    metrics = run_metrics(handle)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False) + "\n",
                                      encoding="utf-8")

    figures: list[tuple[Path, str]] = []
    notes: list[str] = []
    figures.append((_probes_figure(handle, params, out / "probes.png", wave),
                    "Wave probes η1 (1 cm) and η2 (5 cm) from each wall against t/T"
                    + (f"; dashed: experiment {wave_name}" if wave else "")))
    has_particles = (handle.path / "particles.nc").is_file()
    has_surface = (handle.path / "surface.nc").is_file()
    if has_particles:
        figures.append((_snapshots_figure(handle, params, out / "snapshots.png"),
                        "Free surface at phases of the last period, particles coloured by pressure"))
    else:
        notes.append("no particles.nc: no snapshots, animation or breaking detection")
    if has_surface:
        figures.append((_spacetime_figure(handle, params, metrics, out / "spacetime.png"),
                        "Wave height η/H in the time-space plane over the last periods; dashed and "
                        "dotted lines run at √(gH) and 2√(gH) from each tracked front's start"))
    else:
        notes.append("no surface.nc: no space-time field or bore celerity")
    if (handle.path / "pressure.nc").is_file():
        figures.append((pressure_figure(handle, params, out / "pressure.png", pressure),
                        "Wall-pressure sensors (gauge, docs/method.md M17) against t/T"
                        + (f"; dashed: experiment {pressure_name}" if pressure else "")))
    if (handle.path / "loads.nc").is_file():
        figures.append((loads_figure(handle, params, out / "loads.png"),
                        "Force of the liquid on the tank per unit breadth and its moment, from "
                        "the wall pressure integrated along the walls (docs/method.md M18)"))
    figures.append((_maxima_figure(metrics, params, out / "maxima.png"),
                    "Per-period maxima at each probe: the steady state is reached when they stop changing"))
    if has_particles:
        figures.append((_animation(handle, params, out / "animation.gif"),
                        "Free surface over the last period in the laboratory frame; the tank "
                        "outline moves with the tank displacement"))

    summary = {}
    try:
        summary = handle.summary
    except FileNotFoundError:
        notes.append("no summary.json: the run may still be going")
    cfg = params["config"]
    derived = cfg.get("derived", {})
    info = [
        ["case", params["case"]], ["status", summary.get("status", "unknown")],
        ["description", cfg.get("description", "")],
        ["H (m)", params["fill_depth"]], ["L (m)", params["tank_length"]],
        ["A (m)", cfg.get("motion", {}).get("amplitude")],
        ["ω/ω1", derived.get("frequency_ratio")], ["T (s)", params["period"]],
        *_discretisation(cfg, derived),
        ["simulated time (s)", summary.get("simulated_time_s")],
        ["wall time (s)", summary.get("wall_time_s")],
    ]
    body = [f"<h1>sloshsph report: {html.escape(params['case'])}</h1>",
            f"<p class='note'>Run folder {html.escape(str(handle.path.resolve()))}</p>",
            _table(["quantity", "value"], info)]
    for note in notes:
        body.append(f"<p class='note'>{html.escape(note)}</p>")
    body.append("<h2>Bore metrics</h2>")
    body.append("<p class='note'>Also in metrics.json; definitions in sloshsph.analysis.run_metrics. "
                "Per-period values of a probe use windows between its quiet phases (the trough "
                "between two impacts), so the first, incomplete window is empty (–).</p>")
    body.append(_metrics_html(metrics))
    body.append("<h2>Figures</h2>")
    body.extend(_embed(path, caption) for path, caption in figures)
    page = ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>sloshsph report: {html.escape(params['case'])}</title>"
            f"<style>{_STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
    (out / "index.html").write_text(page, encoding="utf-8")
    return out
