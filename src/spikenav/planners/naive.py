"""The Naive planner: the shortest route ignoring the cost map.

``naive`` is the true shortest route in metres. ``naive(legacy=True)`` is the paper's "Naive"
planner, **a reconstruction of the published behaviour**: the released A* (``astar_legacy``,
itself a reconstruction) run on the untrained map, where every delay is 1, then scored on the
trained map. With all delays equal, ties are everywhere, so the tie rules decide the path; they
were chosen to reproduce the published Naive row (47.73 m / 21.85): the heap orders
``(f, node id)`` with ties to the lower id, neighbours in ascending id, updates only on a strict
improvement (see :mod:`spikenav.planners.astar_legacy`).
"""

from __future__ import annotations

import numpy.typing as npt

from spikenav.core.arrays import IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import PathBatch
from spikenav.planners._tree import TreePlanner
from spikenav.planners.astar_legacy import LegacyAStarPlanner
from spikenav.planners.base import PlanResult, make_result, register


@register("naive")
class NaivePlanner(TreePlanner):
    """Shortest path in metres (Dijkstra on ``graph.edge_length_m``), cost ignored.

    Ties (equal length to ``1e-9``) go to the lower normalized cost. Paths are still scored on
    the given cost map.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Used only to score the paths.
    legacy : bool
        The paper's Naive planner instead: the released A* (``astar_legacy``) searched on the
        untrained map, where every delay is equal, scored on ``costmap`` (Table II, 47.73 m /
        21.85). It is not a shortest-path planner: its heuristic/cost bug makes it favour
        straight grid lines, so it is slightly longer than the true shortest route.
    """

    name = "naive"

    def __init__(self, graph: WaypointGraph, costmap: CostMap, legacy: bool = False) -> None:
        self.legacy = bool(legacy)
        self._setup(graph, costmap, graph.edge_length_m, costmap.values)
        self._inner = LegacyAStarPlanner(graph, costmap, uniform=True) if self.legacy else None

    def plan_nodes(self, start: int, goal: int) -> IntArray:
        """Return the node path ``start -> goal`` (with ``legacy``: the released A*'s on uniform costs)."""
        if self._inner is not None:
            return self._inner.plan_nodes(start, goal)
        return super().plan_nodes(start, goal)

    def plan(self, start: int, goal: int) -> PlanResult:
        """Plan ``start -> goal`` on uniform costs, scored on the real cost map."""
        if self._inner is None:
            return super().plan(start, goal)
        nodes = self._inner.plan_nodes(start, goal)
        return make_result(self.graph, self.costmap, nodes, self.name, steps=self._inner.last_expanded)

    def plan_many(self, starts: npt.ArrayLike, goals: npt.ArrayLike | None = None) -> PathBatch:
        """Plan every ``starts[i] -> goals[i]`` as one batch, by the released A* with ``legacy``."""
        if self._inner is not None:
            return self._inner.plan_many(starts, goals)
        return super().plan_many(starts, goals)
