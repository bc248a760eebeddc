"""The authors' released A*, kept (and labelled) to reproduce the paper's Table II.

**A reconstruction of the published behaviour, not the authors' code.** It was rebuilt from
what the paper and the release show (Table II's A* and Naive rows on ``fixed_wgts.pkl``);
where several rules give the same published numbers, the tie rules below were *chosen* to
match Python ``heapq`` as the released analysis used it: the heap orders ``(f, node id)`` (ties
to the lower id), neighbours are relaxed in ascending id, a child is updated only on a strict
improvement, and a closed node is never reopened.

Variant (found by reproducing Table II on ``fixed_wgts.pkl``; every detail below was varied
systematically and this combination gives the published A* row 51.73 m / 19.55 and, on the
untrained map, the Naive row 47.73 m / 21.85):

* cost of an edge: the **rounded integer SWP delay** (``costmap.delays``), not the float value;
* heuristic: **Euclidean distance between grid cells** ``(row, col)``, one unit per cell;
* accumulation: ``g(child) = f(parent) + delay(edge)`` with ``f = g + h`` - the parent's whole
  priority, heuristic included, is added to the child's cost (the released bug);
* a binary heap of ``(f, node)`` tuples (Python ``heapq``; ties to the lower node id),
  neighbours in the order of the cell's weights dict (ascending id), a child updated only on a
  strict improvement, a closed set; the search ends when the goal is popped.

Variants that were *not* it (means over the 57086 pairs, length m / cost): float values as the
cost 52.05/19.34; correct accumulation on delays 52.63/19.15; haversine-metre heuristic on
delays 50.33/20.54; squared Euclidean 50.12/20.64; Manhattan 50.46/20.37. Tie-breaking order
(node id, FIFO, LIFO) and ``<`` vs ``<=`` only move the fourth decimal (51.731-51.733 /
19.5485-19.5495), so they are not identifiable from the table; we keep the ``heapq`` order.
"""

from __future__ import annotations

import numpy as np

from spikenav.core.arrays import FloatArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._astar_core import AStarBase
from spikenav.planners.base import PlannerError, register


@register("astar_legacy")
class LegacyAStarPlanner(AStarBase):
    """The released A* (see the module docstring): inadmissible and with a cost-accumulation bug.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Paths are scored on this map.
    cost : {"delays", "values"}
        What the search adds per edge: the integer delays (released behaviour) or the floats.
    uniform : bool
        Search as if every delay were 1 (the untrained map, on which the paper ran its
        "Naive" planner) while still scoring on ``costmap``.
    """

    name = "astar_legacy"
    _hmode = 0
    _legacy = True

    def __init__(self, graph: WaypointGraph, costmap: CostMap, cost: str = "delays", uniform: bool = False) -> None:
        if cost not in ("delays", "values"):
            raise PlannerError(f"astar_legacy cost must be 'delays' or 'values', got {cost!r}")
        if uniform:
            c: FloatArray = np.ones(graph.n_edges)
        else:
            c = np.asarray(costmap.delays if cost == "delays" else costmap.values, np.float64)
        self.cost_kind, self.uniform = cost, bool(uniform)
        self._setup(graph, costmap, c, 1.0)
