"""A* with the Euclidean heuristic the paper used, implemented as textbook A*."""

from __future__ import annotations

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._astar_core import AStarBase
from spikenav.planners.base import register


@register("astar")
class AStarPlanner(AStarBase):
    """A* on the float cost map with the Euclidean grid heuristic.

    Cost of an edge is its combined float value (``costmap.values``, in [1, 10]); the
    heuristic is the Euclidean distance between grid cells (row, col), i.e. "a step of cost at
    least 1 per cell". Textbook A*: ``g(child) = g(parent) + c``, lazy heap of ``(f, node)``
    (ties to the lower id), closed set, no re-expansion.

    This heuristic is **inadmissible** here: a diagonal step covers sqrt(2) cells of Euclidean
    distance but may cost as little as 1, so ``h`` can overestimate the remaining cost and the
    result is not guaranteed optimal (use ``astar_admissible`` or ``dijkstra`` for the optimum).

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
    heuristic_scale : float
        Multiplier of the Euclidean distance (default 1: one cost unit per cell).
    """

    name = "astar"
    _hmode = 0
    _legacy = False

    def __init__(self, graph: WaypointGraph, costmap: CostMap, heuristic_scale: float = 1.0) -> None:
        self._setup(graph, costmap, costmap.values, heuristic_scale)
