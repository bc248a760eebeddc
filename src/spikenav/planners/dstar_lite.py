"""D* Lite (Koenig & Likhachev 2002) with incremental replanning, in numba.

The search runs backwards from the goal (``g``/``rhs`` are costs *to* the goal), so the start
may move and edge costs may change between queries while the work already done is reused::

    p = DStarLitePlanner(graph, costmap)
    p.plan(s, g)                                  # full search
    p.update_costs([e1, e2], [9.0, 1.5])          # only the affected vertices are repaired
    p.replan()                                    # = p.plan(s, g) on the changed map

This is the optimised version of the paper's Fig. 4 with a lazy heap: a vertex's queue entry is
valid while its stored key equals the key it was pushed with. The heuristic is the Chebyshev
grid distance times the least cost per step (admissible and consistent, see
:func:`~spikenav.planners.astar_admissible.chebyshev_scale`); if a cost change lowers that bound
the state is rebuilt so that the heuristic stays consistent. Results equal Dijkstra's costs.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spikenav.core.arrays import FloatArray, IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap, to_delays
from spikenav.planners._common import PathBatch, as_pairs, check_nodes, csr_both_ways, no_path, run_two_pass
from spikenav.planners._dstar_kernels import (
    compute_shortest_path,
    extract_path,
    init_search,
    plan_pairs,
    update_edge,
)
from spikenav.planners.astar_admissible import chebyshev_scale
from spikenav.planners.base import PlannerError, PlanResult, make_result, register


@register("dstar_lite")
class DStarLitePlanner:
    """D* Lite on the float cost map, with incremental replanning after cost changes.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Initial edge costs (``values``); :meth:`update_costs` changes the planner's own copy.

    Notes
    -----
    ``plan(start, goal)`` reuses the search state when the goal is unchanged (a moved start
    only raises ``km``, as in the paper); a new goal starts a fresh search. After
    :meth:`update_costs`, :meth:`replan` (or ``plan`` with the same goal) repairs only the
    affected part of the search. Results are scored on the current (updated) costs.
    """

    name = "dstar_lite"

    def __init__(self, graph: WaypointGraph, costmap: CostMap) -> None:
        self.graph, self.costmap = graph, costmap
        self._csr = csr_both_ways(graph)
        self._indptr, self._indices, _, _, self._edge_src = self._csr
        self._rowcol = np.ascontiguousarray(graph.rowcol, np.int64)
        self._cost = np.array(costmap.values, dtype=np.float64)
        if len(self._cost) and self._cost.min() <= 0:
            raise PlannerError("D* Lite needs positive edge costs")
        self.hscale = chebyshev_scale(graph, self._cost)
        n = graph.n_nodes
        self._g, self._rhs = np.empty(n), np.empty(n)
        self._inU = np.zeros(n, np.bool_)
        self._key1, self._key2 = np.empty(n), np.empty(n)
        cap = 4 * n + 16
        self._h1, self._h2, self._hn = np.empty(cap), np.empty(cap), np.empty(cap, np.int64)
        # the search state in the order the kernels take it
        self._search = (self._g, self._rhs, self._inU, self._key1, self._key2, self._h1, self._h2, self._hn)
        self._size = 0
        self._km = 0.0
        self.start: int | None = None
        self.goal: int | None = None
        self.last_expanded = 0
        self._scoring = costmap

    # -------------------------------------------------------------- state
    def _reset(self, start: int, goal: int) -> None:
        self.start, self.goal, self._km = start, goal, 0.0
        self._size = init_search(self.graph.n_nodes, goal, start, *self._search, self._rowcol, self.hscale)

    def _compute(self, start: int, goal: int) -> None:
        self._size, self.last_expanded = compute_shortest_path(
            *self._graph_args(), start, goal, self._km, *self._search, self._size
        )

    def _graph_args(self) -> tuple[IntArray, IntArray, IntArray, IntArray, IntArray, FloatArray, IntArray, float]:
        """The graph, costs and heuristic scale, in the order the kernels take them."""
        return (*self._csr, self._cost, self._rowcol, self.hscale)

    @property
    def costs(self) -> FloatArray:
        """The planner's current edge costs (read-only view)."""
        v: FloatArray = self._cost.view()
        v.setflags(write=False)
        return v

    def cost_to_goal(self, node: int) -> float:
        """Least cost from ``node`` to the current goal as far as the search has established it."""
        return float(min(self._g[int(node)], self._rhs[int(node)]))

    # -------------------------------------------------------------- queries
    def plan_nodes(self, start: int, goal: int) -> IntArray:
        """Return the node path ``start -> goal``, start first, reusing the search of the previous call where it can.

        A new goal restarts the search; a moved start keeps it (D* Lite's key modifier grows).

        Raises
        ------
        NoPathError
            If ``goal`` cannot be reached from ``start``.
        """
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        if self.goal != goal or self.start is None:
            self._reset(start, goal)
        elif start != self.start:
            self._km += self.hscale * float(np.max(np.abs(self._rowcol[self.start] - self._rowcol[start])))
            self.start = start
        self._compute(start, goal)
        out = np.empty(self.graph.n_nodes, np.int64)
        k = extract_path(self._indptr, self._indices, self._cost, self._g, self._rhs[start], start, goal, out)
        if k == 0:
            raise no_path(self.graph, start, goal)
        return out[:k].copy()

    def plan(self, start: int, goal: int) -> PlanResult:
        """Plan ``start -> goal`` (see :meth:`plan_nodes`); ``steps`` counts the nodes expanded."""
        nodes = self.plan_nodes(start, goal)
        return make_result(self.graph, self._scoring, nodes, self.name, steps=self.last_expanded)

    def update_costs(self, edge_ids: npt.ArrayLike, new_values: npt.ArrayLike) -> None:
        """Change the cost of some edges; the next :meth:`replan`/:meth:`plan` repairs the search.

        Parameters
        ----------
        edge_ids : int array
        new_values : float array (positive), one per edge id
        """
        e = np.atleast_1d(np.asarray(edge_ids, np.int64))
        v = np.broadcast_to(np.asarray(new_values, np.float64), e.shape).copy()
        if len(e) and (e.min() < 0 or e.max() >= self.graph.n_edges):
            raise PlannerError("edge id out of range")
        if len(v) and (not np.all(np.isfinite(v)) or v.min() <= 0):
            raise PlannerError("D* Lite needs finite positive edge costs")
        if len(e) == 0:
            return
        active = self._active()
        for k in range(len(e)):
            if active is None:
                self._cost[e[k]] = v[k]
            else:
                self._size = update_edge(
                    int(e[k]),
                    float(v[k]),
                    self._indptr,
                    self._indices,
                    self._edge_src,
                    self._cost,
                    *self._search,
                    self._size,
                    self._rowcol,
                    self.hscale,
                    *active,
                    self._km,
                )
        new_scale = chebyshev_scale(self.graph, self._cost)
        if new_scale < self.hscale:
            # the heuristic would overestimate: rebuild the search with the new bound
            self.hscale = new_scale
            if active is not None:
                self._reset(*active)
        cm = self.costmap
        self._scoring = CostMap(
            self._cost.copy(),
            to_delays(np.maximum(self._cost, 1e-12), cm.delay_resolution),
            cm.layers,
            cm.delay_resolution,
        )

    def _active(self) -> tuple[int, int] | None:
        """The ``(start, goal)`` of the search state, None before the first plan."""
        if self.start is None or self.goal is None:
            return None
        return self.start, self.goal

    def replan(self) -> PlanResult:
        """Plan again from the current start to the current goal after :meth:`update_costs`."""
        active = self._active()
        if active is None:
            raise PlannerError("replan() needs a previous plan(start, goal)")
        return self.plan(*active)

    def plan_many(self, starts: npt.ArrayLike, goals: npt.ArrayLike | None = None) -> PathBatch:
        """Paths for many pairs: one D* Lite per distinct goal (in parallel), the start moving between
        its pairs so the search state is reused. Uses the planner's current costs.
        """
        S, G = as_pairs(starts, goals)
        if not len(S):
            return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
        check_nodes(self.graph, S.min(), S.max(), G.min(), G.max())
        gorder = np.argsort(G, kind="stable").astype(np.int64)
        ug, first = np.unique(G[gorder], return_index=True)
        gstart = np.concatenate([first, [len(S)]]).astype(np.int64)
        args = (*self._graph_args(), ug.astype(np.int64), gstart, gorder, S)
        dummy = np.zeros(1, np.int64)
        return run_two_pass(
            lambda lens: plan_pairs(*args, lens, dummy, dummy, False),
            lambda flat, offsets: plan_pairs(*args, dummy, flat, offsets, True),
            len(S),
        )
