"""The seed's response curve and bore-occurrence diagram (its figure 1), as a sweep.

``sloshsph rao`` sweeps omega/omega1 over [0.8, 1.8] for H = 0.06 L, A = 0.03 L on the
C47 tank and plots

* ``rao.png``: the mean maximum wave height at 5 cm from the wall over H
  (``analysis.probe_mean_maximum``, the number of the member's metrics.json), against
  omega/omega1, beside the linear-theory amplitude at the same point (docs/method.md
  §V2; unbounded at resonance, which is the point of the comparison);
* ``occurrence.png``: the (H/L, omega/omega1) plane with the bore band of docs/method.md
  §V4 and each member marked by its regime (``analysis.classify_regime``).

The plots read only the sweep table (rows as in summary.csv), so they can be redrawn from
a finished sweep folder without running anything.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import theory
from ..analysis import PROBE_X
from ..config import load_config
from ..errors import ConfigError
from ..schemes import PARTICLES, family
from .definition import Sweep, make_sweep

__all__ = ["RAO_BASE", "RAO_DEFAULTS", "RAO_RATIOS", "parse_ratios", "plot_occurrence",
           "plot_rao", "rao_sweep"]

RAO_BASE = "C47"
RAO_RATIOS = "0.8:1.8:11"
"""Default omega/omega1 values: 11 from 0.8 to 1.8 (the seed's range, steps of 0.1)."""

RAO_DEFAULTS: dict[str, Any] = {
    "numerics.particles_per_depth": 6,  # C47's coarse default: ~4 min per member on one core
    "run.periods": 8,                   # the mean maximum: over the steady periods, else the last 3
    "output.snapshot_interval": 0.0,    # no particle snapshots: probes and surface suffice
    # stop a member once its 5 cm probe (the curve's) is steady by the report's rule:
    # run.periods becomes a cap, and no member runs periods its mean maximum does not use
    "run.stop_when_steady": True,
    "run.steady_probes": [PROBE_X],
}
"""Resolution and length of each ``sloshsph rao`` member (``--set`` overrides them)."""

_REGIME_STYLE = {
    "standing wave": dict(marker="o", color="tab:blue"),
    "bore": dict(marker="^", color="tab:orange"),
    "undular bore": dict(marker="s", color="tab:green"),
    "breaking": dict(marker="D", color="tab:red"),
    "unknown": dict(marker="x", color="0.5"),
    "failed": dict(marker="x", color="black"),
    "undecided": dict(marker="*", color="tab:purple"),  # rao --ppd: regimes differ (rao_uncertainty)
}


def parse_ratios(text: str, key: str = "--ratios") -> list[float]:
    """``"0.8:1.8:11"`` (start:stop:count, both ends included) or ``"0.8,0.9,1.2"``;
    ``key`` names the option in the error (``--depth-ratios`` parses the same way)."""
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise ValueError
            values = np.linspace(start, stop, count) if count > 1 else np.array([start])
        else:
            values = np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError:
        raise ConfigError(f"expected START:STOP:COUNT (e.g. {RAO_RATIOS}) or a comma-separated "
                          f"list, got {text!r}", key=key) from None
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ConfigError(f"needs positive values, got {text!r}", key=key)
    # rounded so that folder names read frequency_ratio-0.9, not 0.9000000000000001
    return [round(float(v), 10) for v in values]


def rao_sweep(depth_ratio: float = 0.06, amplitude_ratio: float = 0.03,
              ratios: Sequence[float] | None = None, overrides: Mapping[str, Any] | None = None,
              out: str | os.PathLike | None = None) -> Sweep:
    """The sweep of ``sloshsph rao``: omega/omega1 over ``ratios`` on the C47 tank.

    H = depth_ratio L and A = amplitude_ratio L, L the base's tank length (after
    ``overrides``, which replace the defaults in RAO_DEFAULTS and these two as well).
    Default folder: ``sweeps/rao-h<H/L>-a<A/L>``.
    """
    for key, value in (("--depth-ratio", depth_ratio), ("--amplitude-ratio", amplitude_ratio)):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"must be positive, got {value!r}", key=key)
    user = dict(overrides or {})
    length = load_config(RAO_BASE, user).tank.length
    name = f"rao-h{depth_ratio:g}-a{amplitude_ratio:g}"
    fixed = {"name": name, **RAO_DEFAULTS, "tank.fill_depth": depth_ratio * length,
             "motion.amplitude": amplitude_ratio * length, **user}
    ratios = list(ratios) if ratios is not None else parse_ratios(RAO_RATIOS)
    return make_sweep(RAO_BASE, {"motion.frequency_ratio": ratios}, fixed,
                      out=out if out is not None else Path("sweeps") / name)


def model_label(overrides: Mapping[str, Any] | None = None) -> str:
    """The legend's name of the members' model: "SPH" for a particle scheme, else the
    scheme's name ("SWE", "SGN": the depth-averaged models, docs/method.md §D)."""
    scheme = load_config(RAO_BASE, dict(overrides or {})).numerics.scheme
    return "SPH" if family(scheme) == PARTICLES else scheme.upper()


# ----------------------------------------------------------------------------- plots


def _number(value: Any) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return math.nan
    return value


def _groups(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[float, float, float], list[Mapping]]:
    """Rows by (H/L, A/L, L), rounded: one theory curve per group."""
    groups: dict[tuple[float, float, float], list[Mapping]] = {}
    for row in rows:
        key = (round(_number(row.get("depth_ratio")), 6), round(_number(row.get("amplitude_ratio")), 6),
               round(_number(row.get("tank_length")), 6))
        groups.setdefault(key, []).append(row)
    return groups


def _linear_curve(depth_ratio: float, amplitude_ratio: float, length: float,
                  ratios: np.ndarray, probe_x: float) -> np.ndarray:
    """Linear steady amplitude at probe_x over H, per omega/omega1 (NaN at exact resonance)."""
    depth, amplitude = depth_ratio * length, amplitude_ratio * length
    omega1 = float(theory.natural_frequency(1, length, depth))
    curve = np.full(ratios.shape, math.nan)
    for i, r in enumerate(ratios):
        try:
            curve[i] = float(theory.linear_sway_steady_amplitude(
                probe_x, length, depth, amplitude, r * omega1, n_modes=200)) / depth
        except ValueError:  # exactly on a natural frequency
            pass
    return curve


def _regime(row: Mapping[str, Any]) -> str:
    if row.get("status") != "completed":
        return "failed"
    regime = row.get("regime")
    return regime if regime in _REGIME_STYLE else "unknown"


def _save(fig: Figure, png: str | os.PathLike) -> Path:
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(png, dpi=120)
    return png


def plot_rao(rows: Sequence[Mapping[str, Any]], png: str | os.PathLike,
             probe_x: float = PROBE_X, model: str = "SPH") -> Path:
    """Mean maximum eta at ``probe_x`` over H against omega/omega1, with linear theory.

    ``rows`` as in the sweep table (summary.csv): ``frequency_ratio``, ``depth_ratio``,
    ``amplitude_ratio``, ``tank_length``, ``status``, ``regime`` and
    ``eta_max_mean_x<probe_x>``. Markers show each member's regime; failed members are
    left out. Returns the PNG path.
    """
    column = f"eta_max_mean_x{probe_x:g}"
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    measured_max, measured_min = 0.0, 0.0
    all_ratios = [_number(r.get("frequency_ratio")) for r in rows]
    finite_ratios = [r for r in all_ratios if math.isfinite(r)]
    lo = min(finite_ratios + [0.8]) - 0.05
    hi = max(finite_ratios + [1.8]) + 0.05
    grid = np.linspace(lo, hi, 601)
    for (h_l, a_l, length), members in _groups(rows).items():
        label = f"H/L = {h_l:g}, A/L = {a_l:g}"
        if math.isfinite(h_l) and math.isfinite(a_l) and math.isfinite(length) and h_l > 0:
            ax.plot(grid, _linear_curve(h_l, a_l, length, grid, probe_x), color="0.4", lw=1.0,
                    ls="--", label=f"linear theory, {label}")
        done = [m for m in members if m.get("status") == "completed"]
        done.sort(key=lambda m: _number(m.get("frequency_ratio")))
        x = np.array([_number(m.get("frequency_ratio")) for m in done])
        depth = h_l * length
        y = np.array([_number(m.get(column)) for m in done]) / depth if done else np.array([])
        if y.size:
            ax.plot(x, y, color="0.2", lw=0.8)
            finite = y[np.isfinite(y)]
            measured_max = max(measured_max, float(finite.max()) if finite.size else 0.0)
            measured_min = min(measured_min, float(finite.min()) if finite.size else 0.0)
        for regime in _REGIME_STYLE:
            pick = [i for i, m in enumerate(done) if _regime(m) == regime]
            if pick:
                ax.plot(x[pick], y[pick], ls="none", ms=7, label=f"{model}: {regime}",
                        **_REGIME_STYLE[regime])
    ax.set_xlim(lo, hi)
    ax.set_ylim(min(0.0, 1.2 * measured_min), max(1.0, 1.6 * measured_max))
    ax.set_xlabel(r"$\omega/\omega_1$")
    ax.set_ylabel(rf"mean max $\eta$ at x = {probe_x * 100:g} cm, $/H$")
    ax.set_title("Response to sway: mean maximum wave height near the wall")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _save(fig, png)


def plot_occurrence(rows: Sequence[Mapping[str, Any]], png: str | os.PathLike,
                    model: str = "SPH", marker_size: float = 8.0) -> Path:
    """The (H/L, omega/omega1) plane: theory's bore band and each member's regime.

    The band is ``theory.bore_band`` for each A/L in the rows: shaded, the band shifted by
    3 A/L (nonlinear shallow water); dashed, the leading-order edges 1 -/+ 1.559 sqrt(A/L).
    The dotted line is the depth where the response turns from hard to soft spring
    (``theory.critical_depth_ratio``); the band is a shallow-water result, blurred by
    dispersion as H/L grows. Returns the PNG path.
    """
    fig = Figure(figsize=(6.5, 4.8))
    ax = fig.add_subplot(1, 1, 1)
    depth_ratios = [_number(r.get("depth_ratio")) for r in rows]
    freq = [_number(r.get("frequency_ratio")) for r in rows]
    h_max = max([d for d in depth_ratios if math.isfinite(d)] + [0.3]) * 1.15
    h_max = max(h_max, theory.critical_depth_ratio() * 1.1)
    amplitude_ratios = sorted({round(_number(r.get("amplitude_ratio")), 6) for r in rows
                               if math.isfinite(_number(r.get("amplitude_ratio")))
                               and _number(r.get("amplitude_ratio")) > 0})
    shades = ["tab:orange", "tab:purple", "tab:cyan", "tab:olive"]
    band_edges = []
    for k, a_l in enumerate(amplitude_ratios):
        colour = shades[k % len(shades)]
        lo, hi = (float(v) for v in theory.bore_band(a_l, shifted=True))
        lo0, hi0 = (float(v) for v in theory.bore_band(a_l, shifted=False))
        band_edges += [lo, hi, lo0, hi0]
        ax.axhspan(lo, hi, color=colour, alpha=0.18,
                   label=f"bore band, A/L = {a_l:g}: {lo:.3f}-{hi:.3f}")
        for edge in (lo0, hi0):
            ax.axhline(edge, color=colour, ls="--", lw=0.9)
    if amplitude_ratios:
        ax.plot([], [], color="0.3", ls="--", lw=0.9, label=r"leading order $1 \pm 1.559\sqrt{A/L}$")
    critical = theory.critical_depth_ratio()
    ax.axvline(critical, color="0.3", ls=":", lw=1.0,
               label=f"H/L = {critical:.4f}: hard / soft spring")
    seen = set()
    for row, h_l, r in zip(rows, depth_ratios, freq):
        if not (math.isfinite(h_l) and math.isfinite(r)):
            continue
        regime = _regime(row)
        label = None if regime in seen else f"{model}: {regime}"
        seen.add(regime)
        ax.plot([h_l], [r], ls="none", ms=marker_size, label=label, **_REGIME_STYLE[regime])
    finite_freq = [f for f in freq if math.isfinite(f)] + band_edges + [0.8, 1.8]
    ax.set_xlim(0.0, h_max)
    ax.set_ylim(min(finite_freq) - 0.05, max(finite_freq) + 0.05)
    ax.set_xlabel("H/L")
    ax.set_ylabel(r"$\omega/\omega_1$")
    ax.set_title("Occurrence of bores (theory band) and the swept runs")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return _save(fig, png)
