"""The RRT* of the authors' released code, the paper's RRT* rows (numba, seeded, batched).

A reconstruction of the released planner's behaviour as written up in ``../shared/README.md``
("Behaviour of the released RRT*"); it is not the textbook RRT* (that one is ``rrtstar``).
On the waypoint graph, with the combined float costs (``costmap.values``, rescaled 1..10,
not rounded):

1. the tree starts as the start node; every other node is a *candidate*;
2. repeat: draw a candidate uniformly at random; take the tree node nearest to it (Euclidean
   distance in grid ``(row, col)`` units; ties: the earliest-added tree node); among that tree
   node's graph neighbours that are still candidates, take the one nearest the sample (ties:
   the first in neighbour order). If there is none, draw again;
3. *choose*: among the candidates that are neighbours of both that tree node and the chosen
   neighbour, one with a cheaper edge from the tree node replaces the chosen neighbour (the
   new node changes, not its parent);
4. the new node joins with the tree node as parent; its cost is the parent's plus the edge's;
5. *rewire*: for each graph neighbour of the new node already in the tree, if that node's cost
   plus the edge cost into the new node is lower, the new node is re-parented to it (only the
   new node moves; it has no children yet, so no subtree cost changes);
6. stop as soon as the goal joins; the path is the goal's chain of parents.

Choices where the write-up leaves room (see ``docs/modelling.md``):

* "neighbour order" is the CSR order, ascending node id; the released pickles list each
  cell's neighbours in that same order;
* candidates are kept in ascending node id; a draw is ``candidates[floor(u * n_candidates)]``
  with ``u`` uniform in [0, 1) from the query's random stream;
* in *choose* and *rewire* the comparisons are strict and run over the neighbours in order
  against the best found so far (the cheapest wins; on equal cost the earlier one);
* with no candidate left next to the tree, or after ``max_draws`` draws, the goal is
  unreachable (:class:`~spikenav.core.errors.NoPathError`; the released code would loop).

Randomness: the same per-pair stream as ``rrtstar`` (:mod:`spikenav.planners._rrt_base`), so
``plan`` and ``plan_many`` give the same path for a pair, independent of thread scheduling.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.core.arrays import BoolArray, FloatArray, IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import find_edge
from spikenav.planners._rrt_base import Int32Array, RRTStarBase, pair_key, store_path, uniform
from spikenav.planners.base import PlannerError, register


@njit(cache=True, inline="always")
def _d2(rc: FloatArray, a: int, b: int) -> float:
    dr: float = rc[a, 0] - rc[b, 0]
    dc: float = rc[a, 1] - rc[b, 1]
    return dr * dr + dc * dc


@njit(cache=True)
def _legacy_query(
    indptr: IntArray,
    indices: IntArray,
    cost: FloatArray,
    rc: FloatArray,
    start: int,
    goal: int,
    key: np.uint64,
    max_draws: int,
    cand: IntArray,
    is_cand: BoolArray,
    order: IntArray,
    parent: IntArray,
    gcost: FloatArray,
) -> int:
    """One query; fills ``parent``. Returns the number of draws, or -1 if the goal never joined."""
    n = indptr.shape[0] - 1
    nc = 0
    for i in range(n):
        parent[i] = -1
        gcost[i] = np.inf
        is_cand[i] = i != start
        if i != start:
            cand[nc] = i
            nc += 1
    order[0] = start
    nt = 1
    gcost[start] = 0.0
    state = np.uint64(key)
    draws = 0
    fails = 0
    while nc > 0 and draws < max_draws:
        draws += 1
        state, u = uniform(state)
        smp = cand[int(u * nc)]
        # nearest tree node (earliest added on ties)
        near = order[0]
        bd = _d2(rc, smp, near)
        for a in range(1, nt):
            t = order[a]
            d = _d2(rc, smp, t)
            if d < bd:
                bd = d
                near = t
        # its candidate neighbour nearest the sample (first in neighbour order on ties)
        v = -1
        bv = np.inf
        ev = -1
        for k in range(indptr[near], indptr[near + 1]):
            w = indices[k]
            if is_cand[w]:
                d = _d2(rc, smp, w)
                if d < bv:
                    bv = d
                    v = w
                    ev = k
        if v < 0:
            fails += 1
            if fails >= n:
                # is any candidate next to the tree at all?
                open_ = False
                for a in range(nt):
                    t = order[a]
                    for k in range(indptr[t], indptr[t + 1]):
                        if is_cand[indices[k]]:
                            open_ = True
                            break
                    if open_:
                        break
                if not open_:
                    return -1
                fails = 0
            continue
        fails = 0
        # choose: a common candidate neighbour with a cheaper edge from `near` replaces v
        for k in range(indptr[v], indptr[v + 1]):
            w = indices[k]
            if w == v or not is_cand[w]:
                continue
            e = find_edge(indptr, indices, near, w)
            if e >= 0 and cost[e] < cost[ev]:
                v = w
                ev = e
        parent[v] = near
        gcost[v] = gcost[near] + cost[ev]
        # rewire: only the new node moves
        for k in range(indptr[v], indptr[v + 1]):
            w = indices[k]
            if is_cand[w] or w == v:
                continue
            e = find_edge(indptr, indices, w, v)
            if e >= 0 and gcost[w] + cost[e] < gcost[v]:
                gcost[v] = gcost[w] + cost[e]
                parent[v] = w
        # v leaves the candidates (kept in ascending id)
        is_cand[v] = False
        j = 0
        while cand[j] != v:
            j += 1
        for a in range(j, nc - 1):
            cand[a] = cand[a + 1]
        nc -= 1
        order[nt] = v
        nt += 1
        if v == goal:
            return draws
    return -1


@njit(cache=True, parallel=True)
def _legacy_many(
    indptr: IntArray,
    indices: IntArray,
    cost: FloatArray,
    rc: FloatArray,
    S: IntArray,
    G: IntArray,
    base: np.uint64,
    max_draws: int,
    lens: IntArray,
    buf: Int32Array,
) -> None:
    n = indptr.shape[0] - 1
    nchunk = min(S.shape[0], 256)
    # Written out, not shared: the batch loop of rrtstar's kernel too; the per-thread scratch and the
    # query kernel differ, and a compiled query passed in would compile the loop once per planner anyway.
    for c in prange(nchunk):
        cand = np.empty(n, np.int64)
        is_cand = np.empty(n, np.bool_)
        order = np.empty(n, np.int64)
        parent = np.empty(n, np.int64)
        gcost = np.empty(n)
        out = np.empty(n, np.int64)
        for q in range(c, S.shape[0], nchunk):
            s, t = S[q], G[q]
            it = (
                0
                if s == t
                else _legacy_query(
                    indptr,
                    indices,
                    cost,
                    rc,
                    s,
                    t,
                    pair_key(base, s, t, n),
                    max_draws,
                    cand,
                    is_cand,
                    order,
                    parent,
                    gcost,
                )
            )
            lens[q] = store_path(parent, s, t, it >= 0, out, buf, q)


@register("rrtstar_legacy")
class LegacyRRTStarPlanner(RRTStarBase):
    """The released RRT* (the paper's RRT* rows); see the module docstring for the exact loop.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Float ``values`` are the edge costs.
    seed : int
        Seed of the :class:`numpy.random.Generator` that keys every query's random stream.
    max_draws : int, optional
        Draw cap per query (default ``1000 * n_nodes``); the goal not joined by then is
        unreachable.
    """

    name = "rrtstar_legacy"
    label = "RRT* (released code)"

    def __init__(self, graph: WaypointGraph, costmap: CostMap, seed: int = 0, max_draws: int | None = None) -> None:
        if max_draws is not None and int(max_draws) < 1:
            raise PlannerError("max_draws must be >= 1")
        self._setup(graph, costmap, seed)
        self.max_draws = int(max_draws) if max_draws is not None else 1000 * max(graph.n_nodes, 1)
        self._rc: FloatArray = np.ascontiguousarray(graph.rowcol, np.float64)
        n = graph.n_nodes
        self._cand: IntArray = np.empty(n, np.int64)
        self._is_cand: BoolArray = np.empty(n, np.bool_)
        self._order: IntArray = np.empty(n, np.int64)
        self._gcost: FloatArray = np.empty(n)

    @property
    def last_draws(self) -> int:
        """Draws the last successful query took (= ``last_iterations``)."""
        return self.last_iterations

    def _query(self, start: int, goal: int, key: np.uint64) -> int:
        return _legacy_query(
            self._indptr,
            self._indices,
            self._cost,
            self._rc,
            start,
            goal,
            key,
            self.max_draws,
            self._cand,
            self._is_cand,
            self._order,
            self._parent,
            self._gcost,
        )

    def _batch(self, starts: IntArray, goals: IntArray, lens: IntArray, buf: Int32Array) -> None:
        _legacy_many(
            self._indptr,
            self._indices,
            self._cost,
            self._rc,
            starts,
            goals,
            np.uint64(self._base),
            self.max_draws,
            lens,
            buf,
        )
