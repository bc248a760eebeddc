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

Randomness: the same per-pair splitmix64 stream as ``rrtstar`` (keyed by ``seed`` through
:class:`numpy.random.Generator` and the (start, goal) pair), so ``plan`` and ``plan_many``
give the same path for a pair, independent of thread scheduling.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.planners._common import PathBatch, as_pairs, check_nodes, find_edge, no_path, trace_to
from spikenav.planners.base import PlannerError, make_result, register
from spikenav.planners.rrtstar import _pair_key, _splitmix


@njit(cache=True, inline="always")
def _d2(rc, a, b):
    dr = rc[a, 0] - rc[b, 0]
    dc = rc[a, 1] - rc[b, 1]
    return dr * dr + dc * dc


@njit(cache=True)
def _legacy_query(indptr, indices, cost, rc, start, goal, key, max_draws, cand, is_cand, order, parent, gcost):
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
        state, r = _splitmix(state)
        u = (r >> np.uint64(11)) * (1.0 / 9007199254740992.0)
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
def _legacy_many(indptr, indices, cost, rc, S, G, base, max_draws, lens, buf):
    """Pair ``q``'s path into ``buf[q, :lens[q]]`` (``lens[q] = 0``: no path); one pass, parallel."""
    n = indptr.shape[0] - 1
    npairs = S.shape[0]
    nchunk = min(npairs, 256)
    for c in prange(nchunk):
        cand = np.empty(n, np.int64)
        is_cand = np.empty(n, np.bool_)
        order = np.empty(n, np.int64)
        parent = np.empty(n, np.int64)
        gcost = np.empty(n)
        out = np.empty(n, np.int64)
        for q in range(c, npairs, nchunk):
            s = S[q]
            t = G[q]
            if s == t:
                k = 1
                out[0] = s
            else:
                key = _pair_key(base, s, t, n)
                it = _legacy_query(indptr, indices, cost, rc, s, t, key, max_draws, cand, is_cand, order, parent, gcost)
                k = 0 if it < 0 else trace_to(parent, s, t, out)
                if k < 0:
                    k = 0
            lens[q] = k
            for i in range(k):
                buf[q, i] = out[i]


@register("rrtstar_legacy")
class LegacyRRTStarPlanner:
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

    def __init__(self, graph, costmap, seed: int = 0, max_draws: int | None = None):
        if max_draws is not None and int(max_draws) < 1:
            raise PlannerError("max_draws must be >= 1")
        self.graph, self.costmap = graph, costmap
        self.seed = int(seed)
        self.max_draws = int(max_draws) if max_draws is not None else 1000 * max(graph.n_nodes, 1)
        self._base = int(np.random.default_rng(self.seed).integers(0, 2**63 - 1))
        self._indptr = np.ascontiguousarray(graph.indptr, np.int64)
        self._indices = np.ascontiguousarray(graph.indices, np.int64)
        self._cost = np.ascontiguousarray(costmap.values, np.float64)
        self._rc = np.ascontiguousarray(graph.rowcol, np.float64)
        n = graph.n_nodes
        self._work = (np.empty(n, np.int64), np.empty(n, np.bool_), np.empty(n, np.int64), np.empty(n, np.int64),
                      np.empty(n))
        self.last_draws = 0

    def pair_key(self, start: int, goal: int) -> int:
        """The random stream's initial state for a pair (as a Python int)."""
        return int(_pair_key(np.uint64(self._base), int(start), int(goal), self.graph.n_nodes))

    def plan_nodes(self, start: int, goal: int) -> np.ndarray:
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        if start == goal:
            return np.array([start], np.int64)
        cand, is_cand, order, parent, gcost = self._work
        key = np.uint64(self.pair_key(start, goal))
        it = _legacy_query(self._indptr, self._indices, self._cost, self._rc, start, goal, key, self.max_draws,
                           cand, is_cand, order, parent, gcost)
        if it < 0:
            raise no_path(self.graph, start, goal)
        self.last_draws = it
        out = np.empty(self.graph.n_nodes, np.int64)
        return out[: trace_to(parent, start, goal, out)].copy()

    def plan(self, start: int, goal: int):
        nodes = self.plan_nodes(start, goal)
        return make_result(self.graph, self.costmap, nodes, self.name, steps=self.last_draws if len(nodes) > 1 else 0)

    def plan_many(self, starts, goals=None) -> PathBatch:
        """Paths for many pairs in one parallel numba call (same paths as :meth:`plan`)."""
        S, G = as_pairs(starts, goals)
        if not len(S):
            return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
        check_nodes(self.graph, S.min(), S.max(), G.min(), G.max())
        n = self.graph.n_nodes
        chunk = max(1, min(len(S), (8 << 20) // (4 * max(n, 1))))  # about 8 MB of path buffer at a time
        paths_flat, all_lens = [], []
        buf = np.empty((chunk, n), np.int32)
        for a in range(0, len(S), chunk):
            s, g = S[a:a + chunk], G[a:a + chunk]
            lens = np.zeros(len(s), np.int64)
            _legacy_many(self._indptr, self._indices, self._cost, self._rc, s, g, np.uint64(self._base),
                         self.max_draws, lens, buf)
            mask = np.arange(n)[None, :] < lens[:, None]
            paths_flat.append(buf[: len(s)][mask].astype(np.int64))
            all_lens.append(lens)
        lens = np.concatenate(all_lens)
        offsets = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
        return PathBatch(np.concatenate(paths_flat), offsets)
