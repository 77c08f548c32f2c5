"""Wall loads: the force and moment of the liquid on the tank from the wall pressure
(docs/method.md §15, M18).

The walls of the tank [0, L] x [0, Ht] are cut into segments about ``spacing`` long; the
pressure is sampled (M17) at their midpoints and integrated by the midpoint rule:

    F = sum_k p_k n_k ds_k,    M = sum_k [(x_k - x_O) n_y,k - (y_k - y_O) n_x,k] p_k ds_k,

n the wall's outward normal (from the liquid into the wall), per unit breadth, in tank
axes, the moment counter-clockwise positive about O. Pure numpy: it runs once per sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WallNodes:
    """Quadrature nodes on the walls: positions ``x, y`` (m), outward normals ``nx, ny``
    and segment lengths ``ds`` (m), bottom, right, lid, left in that order; ``wall`` names
    the wall of each node."""

    x: np.ndarray
    y: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    ds: np.ndarray
    wall: np.ndarray


WALLS = ("bottom", "right", "lid", "left")


def wall_nodes(length: float, height: float, spacing: float) -> WallNodes:
    """Midpoints of segments at most ``spacing`` long (rounded to an integer count per
    wall) on the four walls."""
    parts = []
    # (wall, start point, direction along the wall, its length, outward normal)
    for name, (x0, y0), (tx, ty), extent, (nx, ny) in (
            ("bottom", (0.0, 0.0), (1.0, 0.0), length, (0.0, -1.0)),
            ("right", (length, 0.0), (0.0, 1.0), height, (1.0, 0.0)),
            ("lid", (0.0, height), (1.0, 0.0), length, (0.0, 1.0)),
            ("left", (0.0, 0.0), (0.0, 1.0), height, (-1.0, 0.0))):
        n = max(1, int(round(extent / spacing)))
        s = (np.arange(n) + 0.5) * (extent / n)
        parts.append((x0 + tx * s, y0 + ty * s, np.full(n, nx), np.full(n, ny),
                      np.full(n, extent / n), np.full(n, name)))
    return WallNodes(*(np.concatenate(c) for c in zip(*parts)))


def wall_loads(p: np.ndarray, nodes: WallNodes, x_ref: float, y_ref: float) -> tuple[float, float, float]:
    """M18: (F_x, F_y, M) of the wall pressure ``p`` at ``nodes`` (N/m, N/m, N m/m), the
    moment about (x_ref, y_ref), counter-clockwise positive."""
    fx = p * nodes.nx * nodes.ds
    fy = p * nodes.ny * nodes.ds
    moment = (nodes.x - x_ref) * fy - (nodes.y - y_ref) * fx
    return float(fx.sum()), float(fy.sum()), float(moment.sum())
