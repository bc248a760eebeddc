"""The A* kernel shared by ``astar``, ``astar_admissible`` and ``astar_legacy`` (numba).

One search routine covers the three variants through its arguments:

* ``hmode`` 0: Euclidean distance between grid cells (``rowcol``); 1: Chebyshev distance.
  Either is multiplied by ``hscale``.
* ``legacy`` False: textbook A*, ``g(child) = g(parent) + c(edge)``.
  ``legacy`` True: the authors' released A*, ``g(child) = f(parent) + c(edge)`` where
  ``f = g + h``: the parent's whole priority, heuristic included, is carried into the child.

In all cases: a lazy binary heap of ``(f, node)`` (ties to the lower node id, as Python's
``heapq`` on tuples), neighbours relaxed in ascending id, a child's entry replaced only on a
strict improvement of its ``g``, and a closed set (a node is expanded at most once and closed
neighbours are not relaxed again). The search stops when the goal is popped.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from spikenav.core.arrays import BoolArray, FloatArray, IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import (
    PathBatch,
    as_pairs,
    check_nodes,
    emit_path,
    no_path,
    run_two_pass,
    trace_to,
)
from spikenav.planners._heap import heap_push, pop_open, reset_search, search_scratch
from spikenav.planners.base import PlanResult, make_result


@njit(cache=True, inline="always")
def _h(rowcol: IntArray, hmode: int, hscale: float, v: int, goal: int) -> float:
    dr: int = abs(rowcol[v, 0] - rowcol[goal, 0])
    dc: int = abs(rowcol[v, 1] - rowcol[goal, 1])
    if hmode == 0:
        euclid: float = hscale * np.sqrt(dr * dr + dc * dc)
        return euclid
    return hscale * max(dr, dc)


# Written out, not shared: the parameters open as _astar_many's; numba takes the arrays one by one, and
# packing them in a tuple would only move the list to every caller.
@njit(cache=True)
def astar_search(
    indptr: IntArray,
    indices: IntArray,
    cost: FloatArray,
    rowcol: IntArray,
    hmode: int,
    hscale: float,
    legacy: bool,
    s: int,
    goal: int,
    g: FloatArray,
    f: FloatArray,
    parent: IntArray,
    closed: BoolArray,
    hk: FloatArray,
    ht: FloatArray,
    hn: IntArray,
    stats: IntArray,
) -> int:
    """One query; fills ``parent``. Returns the number of expansions, or -1 if the goal is unreachable.

    ``stats[0]`` receives the number of edge relaxations: out-edges of expanded nodes whose
    target is not closed, for which a tentative ``g`` is computed (the work the SWP's synaptic
    events are compared with).
    """
    reset_search(g, f, parent, closed)
    g[s] = 0.0
    f[s] = _h(rowcol, hmode, hscale, s, goal)
    size = heap_push(hk, ht, hn, 0, f[s], 0.0, s)
    expanded = 0
    relaxed = 0
    # Written out, not shared: the loop's head is dijkstra_tree's (_tree); see there.
    while True:
        u, size = pop_open(hk, ht, hn, size, closed)
        if u < 0:
            break
        expanded += 1
        if u == goal:
            stats[0] = relaxed
            return expanded
        base = f[u] if legacy else g[u]
        for k in range(indptr[u], indptr[u + 1]):
            v = indices[k]
            if closed[v]:
                continue
            relaxed += 1
            ng = base + cost[k]
            if ng < g[v]:
                g[v] = ng
                f[v] = ng + _h(rowcol, hmode, hscale, v, goal)
                parent[v] = u
                size = heap_push(hk, ht, hn, size, f[v], 0.0, v)
    stats[0] = relaxed
    return -1


# Written out, not shared: the parameters of astar_search, then the batch tail (S, G, lens, flat, offsets,
# write) of every two-pass batch kernel (_tree, _swp_batch); numba takes the arrays one by one.
@njit(cache=True, parallel=True)
def _astar_many(
    indptr: IntArray,
    indices: IntArray,
    cost: FloatArray,
    rowcol: IntArray,
    hmode: int,
    hscale: float,
    legacy: bool,
    S: IntArray,
    G: IntArray,
    lens: IntArray,
    flat: IntArray,
    offsets: IntArray,
    write: bool,
) -> None:
    n = indptr.shape[0] - 1
    m = indices.shape[0]
    npairs = S.shape[0]
    nchunk = min(npairs, 256)
    # Written out, not shared: the chunked prange loop of every batch kernel (_astar_core, _tree,
    # _swp_batch); each thread's scratch and each pair's work differ, and a prange body cannot be passed in.
    for c in prange(nchunk):
        g = np.empty(n)
        f = np.empty(n)
        parent = np.empty(n, np.int64)
        closed = np.empty(n, np.bool_)
        hk = np.empty(m + 2)
        ht = np.empty(m + 2)
        hn = np.empty(m + 2, np.int64)
        out = np.empty(n, np.int64)
        stats = np.zeros(1, np.int64)
        for q in range(c, npairs, nchunk):
            s = S[q]
            t = G[q]
            if s == t:
                k = 1
                out[0] = s
            elif (
                astar_search(
                    indptr, indices, cost, rowcol, hmode, hscale, legacy, s, t, g, f, parent, closed, hk, ht, hn, stats
                )
                < 0
            ):
                k = 0
            else:
                k = trace_to(parent, s, t, out)
            emit_path(flat, offsets, lens, q, out, k, write)


class AStarBase:
    """Common machinery of the A* planners (subclasses set the heuristic and cost)."""

    name = "astar"
    _hmode = 0
    _legacy = False

    def _setup(self, graph: WaypointGraph, costmap: CostMap, cost: npt.ArrayLike, hscale: float) -> None:
        self.graph, self.costmap = graph, costmap
        self._indptr = np.ascontiguousarray(graph.indptr, np.int64)
        self._indices = np.ascontiguousarray(graph.indices, np.int64)
        self._rowcol = np.ascontiguousarray(graph.rowcol, np.int64)
        self._cost = np.ascontiguousarray(cost, np.float64)
        self.hscale = float(hscale)
        self._work = search_scratch(graph.n_nodes, graph.n_edges + 2)
        self._stats = np.zeros(1, np.int64)
        self.last_expanded = 0
        self.last_relaxations = 0

    def heuristic(self, node: int, goal: int) -> float:
        """The heuristic value ``h(node)`` towards ``goal``."""
        dr, dc = np.abs(self._rowcol[node] - self._rowcol[goal])
        return self.hscale * (float(np.hypot(dr, dc)) if self._hmode == 0 else float(max(dr, dc)))

    def plan_nodes(self, start: int, goal: int) -> IntArray:
        """Node path only (raises :class:`~spikenav.core.errors.NoPathError`)."""
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        if start == goal:
            self.last_expanded = self.last_relaxations = 0
            return np.array([start], np.int64)
        g, f, parent, closed, hk, ht, hn = self._work
        k = astar_search(
            self._indptr,
            self._indices,
            self._cost,
            self._rowcol,
            self._hmode,
            self.hscale,
            self._legacy,
            start,
            goal,
            g,
            f,
            parent,
            closed,
            hk,
            ht,
            hn,
            self._stats,
        )
        if k < 0:
            raise no_path(self.graph, start, goal)
        self.last_expanded = k
        self.last_relaxations = int(self._stats[0])
        out = np.empty(self.graph.n_nodes, np.int64)
        return out[: trace_to(parent, start, goal, out)].copy()

    def plan(self, start: int, goal: int) -> PlanResult:
        nodes = self.plan_nodes(start, goal)
        return make_result(
            self.graph, self.costmap, nodes, self.name, steps=self.last_expanded, edge_relaxations=self.last_relaxations
        )

    def plan_many(self, starts: npt.ArrayLike, goals: npt.ArrayLike | None = None) -> PathBatch:
        """Paths for many ``(start, goal)`` pairs in one parallel numba call (empty path = unreachable)."""
        S, G = as_pairs(starts, goals)
        if len(S):
            check_nodes(self.graph, S.min(), S.max(), G.min(), G.max())
        args = (self._indptr, self._indices, self._cost, self._rowcol, self._hmode, self.hscale, self._legacy, S, G)
        dummy = np.zeros(1, np.int64)
        if not len(S):
            return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
        return run_two_pass(
            lambda lens: _astar_many(*args, lens, dummy, dummy, False),
            lambda flat, offsets: _astar_many(*args, dummy, flat, offsets, True),
            len(S),
        )
