"""A* with an admissible, consistent heuristic: optimal on the float cost map."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._astar_core import AStarBase
from spikenav.planners.base import register


def chebyshev_scale(graph: WaypointGraph, cost: npt.ArrayLike) -> float:
    """Largest ``k`` with ``cost(e) >= k * chebyshev_steps(e)`` for every edge.

    On an 8-connected grid every edge spans one Chebyshev step, so ``k`` is the least edge
    cost. With it ``h(v) = k * chebyshev(v, goal)`` never overestimates and is consistent
    (``h(u) <= c(u, v) + h(v)`` by the triangle inequality of the Chebyshev metric).
    """
    if graph.n_edges == 0:
        return 0.0
    rc = graph.rowcol
    steps = np.max(np.abs(rc[graph.indices] - rc[graph.edge_src]), axis=1).astype(np.float64)
    c = np.asarray(cost, np.float64)
    ok = steps > 0
    if not np.any(ok) or np.any(~ok):
        # an edge between nodes on the same cell: no positive lower bound per cell
        return 0.0 if np.any(~ok) else float(c.min())
    return float(max(0.0, np.min(c[ok] / steps[ok])))


@register("astar_admissible")
class AdmissibleAStarPlanner(AStarBase):
    """A* with ``h = Chebyshev grid distance x least cost per step``: admissible and consistent.

    The cost is the float ``costmap.values``. Because ``h`` is consistent, the closed set is
    safe and the path is optimal (same cost as ``dijkstra``).

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
    """

    name = "astar_admissible"
    _hmode = 1
    _legacy = False

    def __init__(self, graph: WaypointGraph, costmap: CostMap) -> None:
        self._setup(graph, costmap, costmap.values, chebyshev_scale(graph, costmap.values))
