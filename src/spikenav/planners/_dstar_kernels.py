"""The compiled kernels of D* Lite (:mod:`spikenav.planners.dstar_lite`).

The queue is the shared lazy heap (:mod:`spikenav.planners._heap`) of ``(k1, k2, node)``: a
vertex's entry is valid while ``inU[node]`` holds and its stored key equals the entry's key.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.core.arrays import BoolArray, FloatArray, IntArray
from spikenav.planners._common import emit_path
from spikenav.planners._heap import heap_pop, heap_push

_INF = np.inf


@njit(cache=True, inline="always")
def _kless(a1: float, a2: float, b1: float, b2: float) -> bool:
    return a1 < b1 or (a1 == b1 and a2 < b2)


@njit(cache=True)
def _clean_top(
    h1: FloatArray, h2: FloatArray, hn: IntArray, size: int, inU: BoolArray, key1: FloatArray, key2: FloatArray
) -> int:
    while size > 0:
        u = hn[0]
        if inU[u] and key1[u] == h1[0] and key2[u] == h2[0]:
            break
        _, _, _, size = heap_pop(h1, h2, hn, size)
    return size


@njit(cache=True)
def _insert(
    h1: FloatArray,
    h2: FloatArray,
    hn: IntArray,
    size: int,
    inU: BoolArray,
    key1: FloatArray,
    key2: FloatArray,
    u: int,
    k1: float,
    k2: float,
) -> int:
    if size >= h1.shape[0]:
        # compact: keep only the valid entries (at most one per vertex)
        size = 0
        for v in range(inU.shape[0]):
            if inU[v]:
                size = heap_push(h1, h2, hn, size, key1[v], key2[v], v)
    inU[u] = True
    key1[u] = k1
    key2[u] = k2
    return heap_push(h1, h2, hn, size, k1, k2, u)


# ---------------------------------------------------------------------------- D* Lite core
@njit(cache=True, inline="always")
def _h(rowcol: IntArray, hscale: float, a: int, b: int) -> float:
    h: float = hscale * max(abs(rowcol[a, 0] - rowcol[b, 0]), abs(rowcol[a, 1] - rowcol[b, 1]))
    return h


# Written out, not shared: every D* Lite kernel takes the search state (g .. hn) and graph arrays; numba takes
# arrays one by one, and a tuple of them would only move the list to every caller.
@njit(cache=True)
def _update_vertex(
    u: int,
    g: FloatArray,
    rhs: FloatArray,
    inU: BoolArray,
    key1: FloatArray,
    key2: FloatArray,
    h1: FloatArray,
    h2: FloatArray,
    hn: IntArray,
    size: int,
    rowcol: IntArray,
    hscale: float,
    start: int,
    km: float,
) -> int:
    if g[u] != rhs[u]:
        m = min(g[u], rhs[u])
        k1 = m + _h(rowcol, hscale, start, u) + km
        if not (inU[u] and key1[u] == k1 and key2[u] == m):
            size = _insert(h1, h2, hn, size, inU, key1, key2, u, k1, m)
    else:
        inU[u] = False
    return size


@njit(cache=True)
def _best_succ(indptr: IntArray, indices: IntArray, cost: FloatArray, g: FloatArray, s: int) -> float:
    best = _INF
    for k in range(indptr[s], indptr[s + 1]):
        c = cost[k] + g[indices[k]]
        if c < best:
            best = c
    return best


# Written out, not shared: every D* Lite kernel takes the search state (g .. hn) and graph arrays; numba takes
# arrays one by one, and a tuple of them would only move the list to every caller.
@njit(cache=True)
def init_search(
    n: int,
    goal: int,
    start: int,
    g: FloatArray,
    rhs: FloatArray,
    inU: BoolArray,
    key1: FloatArray,
    key2: FloatArray,
    h1: FloatArray,
    h2: FloatArray,
    hn: IntArray,
    rowcol: IntArray,
    hscale: float,
) -> int:
    """Fresh search state for ``goal``: every vertex unknown, the goal queued; returns the heap size."""
    for i in range(n):
        g[i] = _INF
        rhs[i] = _INF
        inU[i] = False
    rhs[goal] = 0.0
    return _insert(h1, h2, hn, 0, inU, key1, key2, goal, _h(rowcol, hscale, start, goal), 0.0)


# Written out, not shared: the graph arrays open as plan_pairs's and rrtstar's kernels (the CSR both
# ways and the costs), the search state as the other D* Lite kernels'; numba takes the arrays one by one.
@njit(cache=True)
def compute_shortest_path(
    indptr: IntArray,
    indices: IntArray,
    in_indptr: IntArray,
    in_edges: IntArray,
    edge_src: IntArray,
    cost: FloatArray,
    rowcol: IntArray,
    hscale: float,
    start: int,
    goal: int,
    km: float,
    g: FloatArray,
    rhs: FloatArray,
    inU: BoolArray,
    key1: FloatArray,
    key2: FloatArray,
    h1: FloatArray,
    h2: FloatArray,
    hn: IntArray,
    size: int,
) -> tuple[int, int]:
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
def extract_path(
    indptr: IntArray,
    indices: IntArray,
    cost: FloatArray,
    g: FloatArray,
    rhs_start: float,
    start: int,
    goal: int,
    out: IntArray,
) -> int:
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


# Written out, not shared: every D* Lite kernel takes the search state (g .. hn) and graph arrays; numba takes
# arrays one by one, and a tuple of them would only move the list to every caller.
@njit(cache=True)
def update_edge(
    e: int,
    new_cost: float,
    indptr: IntArray,
    indices: IntArray,
    edge_src: IntArray,
    cost: FloatArray,
    g: FloatArray,
    rhs: FloatArray,
    inU: BoolArray,
    key1: FloatArray,
    key2: FloatArray,
    h1: FloatArray,
    h2: FloatArray,
    hn: IntArray,
    size: int,
    rowcol: IntArray,
    hscale: float,
    start: int,
    goal: int,
    km: float,
) -> int:
    """Set edge ``e``'s cost and repair its source vertex; returns the heap size."""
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


# Written out, not shared: the parameters open as compute_shortest_path's, which it calls with them spelled
# out (as rrtstar's batch kernel calls its query); numba takes the arrays one by one.
@njit(cache=True, parallel=True)
def plan_pairs(
    indptr: IntArray,
    indices: IntArray,
    in_indptr: IntArray,
    in_edges: IntArray,
    edge_src: IntArray,
    cost: FloatArray,
    rowcol: IntArray,
    hscale: float,
    goals: IntArray,
    gstart: IntArray,
    gorder: IntArray,
    S: IntArray,
    lens: IntArray,
    flat: IntArray,
    offsets: IntArray,
    write: bool,
) -> None:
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
        size = init_search(n, goal, last, g, rhs, inU, key1, key2, h1, h2, hn, rowcol, hscale)
        for a in range(gstart[i], gstart[i + 1]):
            q = gorder[a]
            s = S[q]
            km += _h(rowcol, hscale, last, s)
            last = s
            size, _ = compute_shortest_path(
                indptr,
                indices,
                in_indptr,
                in_edges,
                edge_src,
                cost,
                rowcol,
                hscale,
                s,
                goal,
                km,
                g,
                rhs,
                inU,
                key1,
                key2,
                h1,
                h2,
                hn,
                size,
            )
            k = extract_path(indptr, indices, cost, g, rhs[s], s, goal, out)
            emit_path(flat, offsets, lens, q, out, k, write)
