"""Footprint and inflation as Nav2's inflation layer (``nav2_costmap_2d`` ``InflationLayer``) defines them.

A cell at distance ``d`` cells (cell centre to the nearest occupied cell's centre, Euclidean)
from an obstacle gets Nav2's cost

* 254 (``LETHAL_OBSTACLE``) on the obstacle (``d == 0``);
* 253 (``INSCRIBED_INFLATED_OBSTACLE``) when ``d * resolution <= inscribed_radius``;
* ``floor(252 * exp(-cost_scaling_factor * (d * resolution - inscribed_radius)))`` when
  ``d <= ceil(inflation_radius / resolution)`` (Nav2's ``cellDistance``), else 0.

Cells of cost 253 or 254 are lethal: they are not waypoints, so every plan keeps more than the
inscribed radius from every occupied cell. Below that, a cell's cost in [1, 10] is the larger of
its own (occupancy) cost and ``1 + 9 * cost / 252`` (Nav2's layers combine by the maximum).
``robot_radius`` sets both the inscribed and the circumscribed radius (a circular robot).
Unknown cells are not inflated (Nav2's ``inflate_unknown: false``).

The distances are found by stamping, around each obstacle cell on an obstacle's rim, the table
of offset distances within the inflation radius (Nav2's cached distance kernel), keeping the
least: the nearest occupied cell of a free cell always lies on a rim (a cell one step closer
would otherwise be occupied). The tests check it against ``scipy.ndimage.distance_transform_edt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from spikenav._util.numbers import is_finite_number
from spikenav.core.layers import CostLayers
from spikenav.formats.nav2.gridmodel import grid_graph, map_frame
from spikenav.formats.nav2.map_server import MapError
from spikenav.formats.parts import ModelParts

LETHAL_OBSTACLE = 254
INSCRIBED_INFLATED_OBSTACLE = 253
#: Nav2's default inflation radius (m) and cost scaling factor.
DEFAULT_INFLATION_RADIUS = 0.55
DEFAULT_COST_SCALING = 10.0


@dataclass(frozen=True)
class Inflation:
    """Nav2 inflation parameters (metres; ``cost_scaling_factor`` per metre)."""

    inscribed_radius: float
    inflation_radius: float = DEFAULT_INFLATION_RADIUS
    cost_scaling_factor: float = DEFAULT_COST_SCALING
    circumscribed_radius: float | None = None

    def __post_init__(self):
        for name in ("inscribed_radius", "inflation_radius", "cost_scaling_factor"):
            v = getattr(self, name)
            if not is_finite_number(v) or v < 0:
                raise MapError(f"{name.replace('_', '-')} must be a finite number >= 0, got {v!r}")
        c = self.circumscribed_radius
        if c is not None and (not math.isfinite(c) or c < self.inscribed_radius):
            raise MapError(f"circumscribed radius {c} m is below the inscribed radius {self.inscribed_radius} m")
        if self.inflation_radius < self.inscribed_radius:
            raise MapError(
                f"inflation radius {self.inflation_radius} m is below the inscribed radius "
                f"{self.inscribed_radius} m: cells within the footprint would not be lethal"
            )

    @classmethod
    def from_options(
        cls,
        robot_radius=None,
        inscribed_radius=None,
        circumscribed_radius=None,
        inflation_radius=None,
        cost_scaling_factor=None,
    ) -> Inflation | None:
        """The inflation of command-line options (None when no footprint is given)."""
        if robot_radius is not None and (inscribed_radius is not None or circumscribed_radius is not None):
            raise MapError("give --robot-radius or --inscribed-radius/--circumscribed-radius, not both")
        inscribed = robot_radius if robot_radius is not None else inscribed_radius
        if inscribed is None:
            if inflation_radius is not None or cost_scaling_factor is not None or circumscribed_radius is not None:
                raise MapError("inflation needs the footprint: give --robot-radius (or --inscribed-radius)")
            return None
        circ = robot_radius if robot_radius is not None else circumscribed_radius
        return cls(
            float(inscribed),
            DEFAULT_INFLATION_RADIUS if inflation_radius is None else float(inflation_radius),
            DEFAULT_COST_SCALING if cost_scaling_factor is None else float(cost_scaling_factor),
            None if circ is None else float(circ),
        )

    def to_meta(self) -> dict:
        """Return the inflation parameters as a dict for the model's metadata."""
        return {
            "inscribed_radius": self.inscribed_radius,
            "circumscribed_radius": self.circumscribed_radius,
            "inflation_radius": self.inflation_radius,
            "cost_scaling_factor": self.cost_scaling_factor,
        }

    def nav2_costs(self, occupied: np.ndarray, resolution: float) -> np.ndarray:
        """Nav2's inflated cost (uint8, 0..254) of every cell of a map whose ``occupied`` cells are lethal."""
        radius = cell_distance(self.inflation_radius, resolution)
        d2 = np.full(occupied.shape, np.iinfo(np.int64).max, np.int64)
        occ = np.ascontiguousarray(occupied, np.bool_)
        _stamp(occ, radius, d2)
        dist = np.sqrt(np.where(d2 <= radius * radius, d2, 0).astype(np.float64))
        within = d2 <= radius * radius
        metres = dist * resolution
        decay = np.floor(
            (INSCRIBED_INFLATED_OBSTACLE - 1) * np.exp(-self.cost_scaling_factor * (metres - self.inscribed_radius))
        )
        cost = np.where(metres <= self.inscribed_radius, INSCRIBED_INFLATED_OBSTACLE, decay)
        cost = np.where(within, cost, 0)
        cost[occ] = LETHAL_OBSTACLE
        return cost.astype(np.uint8)

    def apply(self, occupied: np.ndarray, keep: np.ndarray, cost: np.ndarray, resolution: float):
        """``(keep, cost)`` of a map after inflation: lethal cells dropped, costs raised to
        :func:`cell_cost` of the inflated cost. Raises MapError when no free cell is left.
        """
        nav2 = self.nav2_costs(occupied, resolution)
        lethal = nav2 >= INSCRIBED_INFLATED_OBSTACLE
        out_keep = keep & ~lethal
        if keep.any() and not out_keep.any():
            raise MapError(
                f"inflation with inscribed radius {self.inscribed_radius} m makes every free cell lethal "
                f"(resolution {resolution} m); give a smaller --robot-radius"
            )
        return out_keep, np.maximum(cost, cell_cost(nav2))


def cell_distance(world: float, resolution: float) -> int:
    """Nav2's ``Costmap2D::cellDistance``: a distance in metres as whole cells, rounded up."""
    return int(max(0.0, math.ceil(world / resolution - 1e-9)))


def cell_cost(nav2_cost: np.ndarray) -> np.ndarray:
    """Our cost in [1, 10] of a Nav2 cost 0..252 (``1 + 9 * cost / 252``; lethal costs clip to 10)."""
    return 1.0 + 9.0 * np.minimum(np.asarray(nav2_cost, np.float64), 252.0) / 252.0


@njit(cache=True, nogil=True)
def _stamp(occ, radius, d2):
    """Least squared distance (cells) to an occupied cell, within ``radius`` cells, into ``d2``."""
    H, W = occ.shape
    r2 = radius * radius
    for r in range(H):
        for c in range(W):
            if not occ[r, c]:
                continue
            rim = False
            if r > 0 and not occ[r - 1, c] or r < H - 1 and not occ[r + 1, c]:
                rim = True
            if c > 0 and not occ[r, c - 1] or c < W - 1 and not occ[r, c + 1]:
                rim = True
            d2[r, c] = 0
            if not rim:
                continue
            for dr in range(-radius, radius + 1):
                rr = r + dr
                if rr < 0 or rr >= H:
                    continue
                for dc in range(-radius, radius + 1):
                    q = dr * dr + dc * dc
                    cc = c + dc
                    if q > r2 or cc < 0 or cc >= W:
                        continue
                    if q < d2[rr, cc]:
                        d2[rr, cc] = q


def inflated_parts(model, inflation: Inflation) -> ModelParts:
    """The parts of a grid model with ``inflation`` applied: every cell of its grid without a waypoint counts as
    occupied; lethal waypoints are dropped and every layer's value of a step is raised to at least
    the inflated cost of the cell it enters (per edge, so learned per-edge costs are kept).
    """
    g = model.graph
    H, W = g.shape
    keep = np.zeros((H, W), bool)
    keep[g.rowcol[:, 0], g.rowcol[:, 1]] = True
    res, origin = map_frame(model)
    nav2 = inflation.nav2_costs(~keep, res)
    new_keep, _ = inflation.apply(~keep, keep, np.ones((H, W)), res)
    ng = grid_graph(new_keep, res, origin)
    old_at = np.full((H, W), -1, np.int64)
    old_at[g.rowcol[:, 0], g.rowcol[:, 1]] = np.arange(g.n_nodes)
    src_rc, dst_rc = ng.rowcol[ng.edge_src], ng.rowcol[ng.indices]
    old_edge = _edge_lookup(g, old_at[src_rc[:, 0], src_rc[:, 1]], old_at[dst_rc[:, 0], dst_rc[:, 1]])
    floor = cell_cost(nav2[dst_rc[:, 0], dst_rc[:, 1]])
    layers = CostLayers(ng.n_edges, ())
    for name in model.layers.names:
        layers.add(name, np.maximum(model.layers[name][old_edge], floor))
    meta = {**model.meta, "inflation": inflation.to_meta()}
    return ModelParts(ng, layers, meta)


def _edge_lookup(graph, src, dst) -> np.ndarray:
    """Edge ids of the steps ``src[k] -> dst[k]`` (all must be edges of ``graph``)."""
    n = graph.n_nodes
    keys = graph.edge_src * n + graph.indices
    order = np.argsort(keys, kind="stable")
    want = src * n + dst
    pos = np.minimum(np.searchsorted(keys[order], want), len(keys) - 1)
    if np.any(src < 0) or np.any(dst < 0) or not np.array_equal(keys[order][pos], want):
        raise MapError("the model is not an 8-connected grid model: it cannot be inflated")
    return order[pos]
