"""Dijkstra's algorithm on the float cost map: the optimum every other planner is judged by."""

from __future__ import annotations

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._tree import TreePlanner
from spikenav.planners.base import PlannerError, register


@register("dijkstra")
class DijkstraPlanner(TreePlanner):
    """Least normalized cost (sum of ``costmap.values``); ties go to the shorter path in metres.

    A numba binary-heap Dijkstra. Costs that agree to a relative ``1e-9`` count as a tie.
    ``plan_many`` computes one tree per distinct start in parallel and traces every pair.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
    weight : {"values", "delays"}
        Optimise the float values (default) or the integer SWP delays.
    """

    name = "dijkstra"

    def __init__(self, graph: WaypointGraph, costmap: CostMap, weight: str = "values") -> None:
        if weight not in ("values", "delays"):
            raise PlannerError(f"dijkstra weight must be 'values' or 'delays', got {weight!r}")
        w1 = costmap.values if weight == "values" else costmap.delays
        self.weight = weight
        self._setup(graph, costmap, w1, graph.edge_length_m)
