"""Metric costs on 8-connected grid maps: a move costs its length in metres times the cell cost.

A grid model whose ``meta["costs"]`` is ``"metric"`` (maps imported from Nav2 by default) plans
on these costs instead of the cost of the cell entered alone. A move into cell ``j`` costs

    ``length * c_j``  with ``length`` = resolution (straight) or sqrt(2) * resolution (diagonal)

where ``c_j`` is the usual combined cost in [1, 10] (the chosen layers, summed and rescaled).
That is the cost map's float ``values`` (so a plan's ``normalized_cost`` is metres times cost).
The SWP's integer delays follow at :data:`METRIC_DELAY_UNITS` delay steps per cell length at
cost 1, times the query's delay resolution ``K``:

    ``delay = max(1, round(K * METRIC_DELAY_UNITS * c_j * f))``, ``f`` = 1 or sqrt(2).

Each step's delay is then within 0.5 / (100 K) of its exact (scaled) cost, so a route that is
optimal on the delays is within about 1% of the float optimum (the tests check it against
scipy's Dijkstra on the float costs). ``f`` is taken from the step's direction (rows and columns),
not from the float edge length, so that every straight (diagonal) step into a cell has one delay.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.core.layers import CostMap, to_delays

#: Delay steps per cell length at cost 1 (times the query's delay resolution).
METRIC_DELAY_UNITS = 100
SQRT2 = float(np.sqrt(2.0))


def is_metric(model) -> bool:
    """Whether a model plans on metric costs (``meta["costs"] == "metric"``)."""
    return isinstance(model.meta, dict) and model.meta.get("costs") == "metric"


def step_factors(graph) -> np.ndarray:
    """Per edge, its length in cells: 1 for a straight step, sqrt(2) for a diagonal one (else the
    Euclidean distance of the two cells).
    """
    return graph._cached(
        "step_factors",
        lambda: _factors(
            np.ascontiguousarray(graph.indptr, np.int64),
            np.ascontiguousarray(graph.indices, np.int64),
            np.ascontiguousarray(graph.rowcol, np.int64),
        ),
    )


@njit(cache=True, nogil=True)
def _factors(indptr, indices, rowcol):
    out = np.empty(indices.shape[0], np.float64)
    for u in range(indptr.shape[0] - 1):
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            dr = abs(rowcol[v, 0] - rowcol[u, 0])
            dc = abs(rowcol[v, 1] - rowcol[u, 1])
            out[e] = 1.0 if dr + dc == 1 else (SQRT2 if dr == 1 and dc == 1 else np.sqrt(dr * dr + dc * dc))
    return out


def resolution_of(model) -> float:
    """The model's cell size in metres: the imported map's, else the grid's spacing (from its first steps)."""
    m = model.meta.get("map") if isinstance(model.meta, dict) else None
    if isinstance(m, dict) and "resolution" in m:
        return float(m["resolution"])
    g = model.graph
    if g.n_edges == 0:
        return 1.0
    e = np.arange(min(g.n_edges, 64))
    src = np.searchsorted(g.indptr, e, side="right") - 1
    d = np.abs(g.rowcol[g.indices[e]] - g.rowcol[src]).astype(np.float64)
    metres = np.linalg.norm(g.xy[g.indices[e]] - g.xy[src], axis=1)
    return float(np.median(metres / np.hypot(d[:, 0], d[:, 1])))


def metric_costmap(model, chosen: tuple[str, ...], delay_resolution: int = 1) -> CostMap:
    """The metric :class:`CostMap` of ``model`` for the chosen layers (see the module docstring)."""
    base = model.layers.costmap(chosen, 1)  # checks the layers; values are the combined costs c
    to_delays(base.values[:0], delay_resolution)  # checks the resolution
    scaled = base.values * step_factors(model.graph)
    values = scaled * resolution_of(model)
    delays = np.maximum(np.rint(scaled * (METRIC_DELAY_UNITS * int(delay_resolution))).astype(np.int64), 1)
    return CostMap(values, delays, chosen, int(delay_resolution))
