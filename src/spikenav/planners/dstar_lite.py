"""D* Lite (Koenig & Likhachev 2002) with incremental replanning, in numba.

The search runs backwards from the goal (``g``/``rhs`` are costs *to* the goal), so the start
may move and edge costs may change between queries while the work already done is reused:

>>> p = DStarLitePlanner(graph, costmap)          # doctest: +SKIP
>>> p.plan(s, g)                                  # full search
>>> p.update_costs([e1, e2], [9.0, 1.5])          # only the affected vertices are repaired
>>> p.replan()                                    # = p.plan(s, g) on the changed map

This is the optimised version of the paper's Fig. 4 with a lazy heap: a vertex's queue entry is
valid while its stored key equals the key it was pushed with. The heuristic is the Chebyshev
grid distance times the least cost per step (admissible and consistent, see
:func:`~spikenav.planners.astar_admissible.chebyshev_scale`); if a cost change lowers that bound
the state is rebuilt so that the heuristic stays consistent. Results equal Dijkstra's costs.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.core.layers import CostMap, to_delays
from spikenav.planners._common import PathBatch, as_pairs, check_nodes, emit_path, no_path
from spikenav.planners.astar_admissible import chebyshev_scale
from spikenav.planners.base import PlannerError, make_result, register

_INF = np.inf


# ---------------------------------------------------------------------------- 2-key lazy heap
@njit(cache=True, inline="always")
def _kless(a1, a2, b1, b2):
    return a1 < b1 or (a1 == b1 and a2 < b2)


@njit(cache=True)
def _hpush(h1, h2, hn, size, k1, k2, node):
    i = size
    h1[i] = k1
    h2[i] = k2
    hn[i] = node
    while i > 0:
        p = (i - 1) >> 1
        if _kless(h1[i], h2[i], h1[p], h2[p]) or (h1[i] == h1[p] and h2[i] == h2[p] and hn[i] < hn[p]):
            h1[i], h1[p] = h1[p], h1[i]
            h2[i], h2[p] = h2[p], h2[i]
            hn[i], hn[p] = hn[p], hn[i]
            i = p
        else:
            break
    return size + 1


@njit(cache=True)
def _hpop(h1, h2, hn, size):
    size -= 1
    h1[0] = h1[size]
    h2[0] = h2[size]
    hn[0] = hn[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        r = c + 1
        if r < size and (_kless(h1[r], h2[r], h1[c], h2[c]) or (h1[r] == h1[c] and h2[r] == h2[c] and hn[r] < hn[c])):
            c = r
        if _kless(h1[c], h2[c], h1[i], h2[i]) or (h1[c] == h1[i] and h2[c] == h2[i] and hn[c] < hn[i]):
            h1[i], h1[c] = h1[c], h1[i]
            h2[i], h2[c] = h2[c], h2[i]
            hn[i], hn[c] = hn[c], hn[i]
            i = c
        else:
            break
    return size


@njit(cache=True)
def _clean_top(h1, h2, hn, size, inU, key1, key2):
    while size > 0:
        u = hn[0]
        if inU[u] and key1[u] == h1[0] and key2[u] == h2[0]:
            break
        size = _hpop(h1, h2, hn, size)
    return size


@njit(cache=True)
def _insert(h1, h2, hn, size, inU, key1, key2, u, k1, k2):
    if size >= h1.shape[0]:
        # compact: keep only the valid entries (at most one per vertex)
        size = 0
        for v in range(inU.shape[0]):
            if inU[v]:
                size = _hpush(h1, h2, hn, size, key1[v], key2[v], v)
    inU[u] = True
    key1[u] = k1
    key2[u] = k2
    return _hpush(h1, h2, hn, size, k1, k2, u)


# ---------------------------------------------------------------------------- D* Lite core
@njit(cache=True, inline="always")
def _h(rowcol, hscale, a, b):
    return hscale * max(abs(rowcol[a, 0] - rowcol[b, 0]), abs(rowcol[a, 1] - rowcol[b, 1]))


@njit(cache=True)
def _update_vertex(u, g, rhs, inU, key1, key2, h1, h2, hn, size, rowcol, hscale, start, km):
    if g[u] != rhs[u]:
        m = min(g[u], rhs[u])
        k1 = m + _h(rowcol, hscale, start, u) + km
        if not (inU[u] and key1[u] == k1 and key2[u] == m):
            size = _insert(h1, h2, hn, size, inU, key1, key2, u, k1, m)
    else:
        inU[u] = False
    return size


@njit(cache=True)
def _best_succ(indptr, indices, cost, g, s):
    best = _INF
    for k in range(indptr[s], indptr[s + 1]):
        c = cost[k] + g[indices[k]]
        if c < best:
            best = c
    return best


@njit(cache=True)
def _init(n, goal, start, g, rhs, inU, key1, key2, h1, h2, hn, rowcol, hscale):
    for i in range(n):
        g[i] = _INF
        rhs[i] = _INF
        inU[i] = False
    rhs[goal] = 0.0
    return _insert(h1, h2, hn, 0, inU, key1, key2, goal, _h(rowcol, hscale, start, goal), 0.0)


@njit(cache=True)
def _compute(indptr, indices, in_indptr, in_edges, edge_src, cost, rowcol, hscale, start, goal, km,
             g, rhs, inU, key1, key2, h1, h2, hn, size):
    """ComputeShortestPath; returns ``(size, expansions)``."""
    expanded = 0
    while True:
        size = _clean_top(h1, h2, hn, size, inU, key1, key2)
        ms = min(g[start], rhs[start])
        s1 = ms + _h(rowcol, hscale, start, start) + km
        if size == 0:
            if rhs[start] > g[start]:
                pass  # cannot happen: an inconsistent vertex is always queued
            break
        t1 = h1[0]
        t2 = h2[0]
        if not (_kless(t1, t2, s1, ms) or rhs[start] > g[start]):
            break
        u = hn[0]
        m = min(g[u], rhs[u])
        n1 = m + _h(rowcol, hscale, start, u) + km
        expanded += 1
        if _kless(t1, t2, n1, m):
            size = _insert(h1, h2, hn, size, inU, key1, key2, u, n1, m)
        elif g[u] > rhs[u]:
            g[u] = rhs[u]
            inU[u] = False
            for a in range(in_indptr[u], in_indptr[u + 1]):
                e = in_edges[a]
                s = edge_src[e]
                if s != goal:
                    c = cost[e] + g[u]
                    if c < rhs[s]:
                        rhs[s] = c
                size = _update_vertex(s, g, rhs, inU, key1, key2, h1, h2, hn, size, rowcol, hscale, start, km)
        else:
            g_old = g[u]
            g[u] = _INF
            if u != goal and rhs[u] == g_old:  # u itself (no self-loops: its own edge term is absent)
                rhs[u] = _best_succ(indptr, indices, cost, g, u)
            size = _update_vertex(u, g, rhs, inU, key1, key2, h1, h2, hn, size, rowcol, hscale, start, km)
            for a in range(in_indptr[u], in_indptr[u + 1]):
                e = in_edges[a]
                s = edge_src[e]
                if s != goal and rhs[s] == cost[e] + g_old:
                    rhs[s] = _best_succ(indptr, indices, cost, g, s)
                size = _update_vertex(s, g, rhs, inU, key1, key2, h1, h2, hn, size, rowcol, hscale, start, km)
    return size, expanded


@njit(cache=True)
def _extract(indptr, indices, cost, g, rhs_start, start, goal, out):
    """Greedy descent on ``cost + g`` from ``start``; returns the node count (0: no path)."""
    n = g.shape[0]
    if min(g[start], rhs_start) == _INF:
        return 0
    k = 0
    s = start
    out[k] = s
    k += 1
    while s != goal:
        if k >= n:
            return 0
        best = -1
        bc = _INF
        for a in range(indptr[s], indptr[s + 1]):
            v = indices[a]
            c = cost[a] + g[v]
            if c < bc:
                bc = c
                best = v
        if best < 0 or bc == _INF:
            return 0
        s = best
        out[k] = s
        k += 1
    return k


@njit(cache=True)
def _update_edge(e, new_cost, indptr, indices, edge_src, cost, g, rhs, inU, key1, key2, h1, h2, hn, size,
                 rowcol, hscale, start, goal, km):
    u = edge_src[e]
    v = indices[e]
    c_old = cost[e]
    cost[e] = new_cost
    if u != goal:
        if c_old > new_cost:
            c = new_cost + g[v]
            if c < rhs[u]:
                rhs[u] = c
        elif rhs[u] == c_old + g[v]:
            rhs[u] = _best_succ(indptr, indices, cost, g, u)
    return _update_vertex(u, g, rhs, inU, key1, key2, h1, h2, hn, size, rowcol, hscale, start, km)


@njit(cache=True, parallel=True)
def _many(indptr, indices, in_indptr, in_edges, edge_src, cost, rowcol, hscale, goals, gstart, gorder, S, lens, flat, offsets, write):
    """Pairs grouped by goal (``gorder[gstart[i]:gstart[i+1]]`` share ``goals[i]``); starts move, state is reused."""
    n = indptr.shape[0] - 1
    for i in prange(goals.shape[0]):
        goal = goals[i]
        g = np.empty(n)
        rhs = np.empty(n)
        inU = np.zeros(n, np.bool_)
        key1 = np.empty(n)
        key2 = np.empty(n)
        cap = 4 * n + 16
        h1 = np.empty(cap)
        h2 = np.empty(cap)
        hn = np.empty(cap, np.int64)
        out = np.empty(n, np.int64)
        km = 0.0
        last = S[gorder[gstart[i]]]
        size = _init(n, goal, last, g, rhs, inU, key1, key2, h1, h2, hn, rowcol, hscale)
        for a in range(gstart[i], gstart[i + 1]):
            q = gorder[a]
            s = S[q]
            km += _h(rowcol, hscale, last, s)
            last = s
            size, _ = _compute(indptr, indices, in_indptr, in_edges, edge_src, cost, rowcol, hscale, s, goal, km,
                               g, rhs, inU, key1, key2, h1, h2, hn, size)
            k = _extract(indptr, indices, cost, g, rhs[s], s, goal, out)
            emit_path(flat, offsets, lens, q, out, k, write)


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

    def __init__(self, graph, costmap):
        self.graph, self.costmap = graph, costmap
        self._indptr = np.ascontiguousarray(graph.indptr, np.int64)
        self._indices = np.ascontiguousarray(graph.indices, np.int64)
        self._in_indptr = np.ascontiguousarray(graph.in_indptr, np.int64)
        self._in_edges = np.ascontiguousarray(graph.in_edges, np.int64)
        self._edge_src = np.ascontiguousarray(graph.edge_src, np.int64)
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
        self._size = 0
        self._km = 0.0
        self.start = self.goal = None
        self.last_expanded = 0
        self._scoring = costmap

    # -------------------------------------------------------------- state
    def _reset(self, start: int, goal: int) -> None:
        self.start, self.goal, self._km = start, goal, 0.0
        self._size = _init(self.graph.n_nodes, goal, start, self._g, self._rhs, self._inU, self._key1, self._key2,
                           self._h1, self._h2, self._hn, self._rowcol, self.hscale)

    def _compute(self) -> None:
        self._size, self.last_expanded = _compute(
            self._indptr, self._indices, self._in_indptr, self._in_edges, self._edge_src, self._cost, self._rowcol,
            self.hscale, self.start, self.goal, self._km, self._g, self._rhs, self._inU, self._key1, self._key2,
            self._h1, self._h2, self._hn, self._size)

    @property
    def costs(self) -> np.ndarray:
        """The planner's current edge costs (read-only view)."""
        v = self._cost.view()
        v.setflags(write=False)
        return v

    def cost_to_goal(self, node: int) -> float:
        """Least cost from ``node`` to the current goal as far as the search has established it."""
        return float(min(self._g[int(node)], self._rhs[int(node)]))

    # -------------------------------------------------------------- queries
    def plan_nodes(self, start: int, goal: int) -> np.ndarray:
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        if self.goal != goal or self.start is None:
            self._reset(start, goal)
        elif start != self.start:
            self._km += self.hscale * float(np.max(np.abs(self._rowcol[self.start] - self._rowcol[start])))
            self.start = start
        self._compute()
        out = np.empty(self.graph.n_nodes, np.int64)
        k = _extract(self._indptr, self._indices, self._cost, self._g, self._rhs[start], start, goal, out)
        if k == 0:
            raise no_path(self.graph, start, goal)
        return out[:k].copy()

    def plan(self, start: int, goal: int):
        nodes = self.plan_nodes(start, goal)
        return make_result(self.graph, self._scoring, nodes, self.name, steps=self.last_expanded)

    def update_costs(self, edge_ids, new_values) -> None:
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
        for k in range(len(e)):
            if self.start is None:
                self._cost[e[k]] = v[k]
            else:
                self._size = _update_edge(int(e[k]), float(v[k]), self._indptr, self._indices, self._edge_src, self._cost,
                                          self._g, self._rhs, self._inU, self._key1, self._key2, self._h1, self._h2, self._hn,
                                          self._size, self._rowcol, self.hscale, self.start, self.goal, self._km)
        new_scale = chebyshev_scale(self.graph, self._cost)
        if new_scale < self.hscale:
            # the heuristic would overestimate: rebuild the search with the new bound
            self.hscale = new_scale
            if self.start is not None:
                self._reset(self.start, self.goal)
        cm = self.costmap
        self._scoring = CostMap(self._cost.copy(), to_delays(np.maximum(self._cost, 1e-12), cm.delay_resolution),
                                cm.layers, cm.delay_resolution)

    def replan(self):
        """Plan again from the current start to the current goal after :meth:`update_costs`."""
        if self.start is None:
            raise PlannerError("replan() needs a previous plan(start, goal)")
        return self.plan(self.start, self.goal)

    def plan_many(self, starts, goals=None) -> PathBatch:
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
        args = (self._indptr, self._indices, self._in_indptr, self._in_edges, self._edge_src, self._cost, self._rowcol,
                self.hscale, ug.astype(np.int64), gstart, gorder, S)
        lens = np.zeros(len(S), np.int64)
        dummy = np.zeros(1, np.int64)
        _many(*args, lens, dummy, dummy, False)
        offsets = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
        flat = np.empty(int(offsets[-1]), np.int64)
        _many(*args, dummy, flat, offsets, True)
        return PathBatch(flat, offsets)
