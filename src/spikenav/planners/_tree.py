"""Single-source shortest-path trees (numba Dijkstra) shared by ``dijkstra`` and ``naive``.

The order is lexicographic on ``(primary, secondary)`` path sums: among paths whose primary
sums agree to within ``TIE_TOL`` the one with the smaller secondary sum wins, then the lower
parent id. Batches compute one tree per distinct start (in parallel) and trace every pair.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from spikenav.core.arrays import BoolArray, FloatArray, IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import PathBatch, as_pairs, check_nodes, emit_path, no_path, run_two_pass, trace_to
from spikenav.planners._heap import heap_push, pop_open, reset_search, search_scratch
from spikenav.planners.base import PlanResult, make_result

#: Relative tolerance under which two primary sums count as equal (float rounding of equal sums).
TIE_TOL = 1e-9


@njit(cache=True, inline="always")
def _better(a1: float, a2: float, b1: float, b2: float) -> bool:
    if b1 == np.inf:
        return a1 < np.inf
    tol = TIE_TOL * max(1.0, abs(b1))
    if a1 < b1 - tol:
        return True
    if a1 <= b1 + tol and a2 < b2 - TIE_TOL * max(1.0, abs(b2)):
        return True
    return False


@njit(cache=True)
def dijkstra_tree(
    indptr: IntArray,
    indices: IntArray,
    w1: FloatArray,
    w2: FloatArray,
    s: int,
    goal: int,
    d1: FloatArray,
    d2: FloatArray,
    parent: IntArray,
    closed: BoolArray,
    hk: FloatArray,
    ht: FloatArray,
    hn: IntArray,
) -> int:
    """Tree from ``s`` (stops early once ``goal >= 0`` is settled). Returns settled count."""
    reset_search(d1, d2, parent, closed)
    d1[s] = 0.0
    d2[s] = 0.0
    size = heap_push(hk, ht, hn, 0, 0.0, 0.0, s)
    settled = 0
    # Written out, not shared: the loop's head is astar_search's (_astar_core); the two searches share
    # the lazy heap, not their order or relaxation, which a shared loop would call per edge.
    while True:
        u, size = pop_open(hk, ht, hn, size, closed)
        if u < 0:
            break
        settled += 1
        if u == goal:
            break
        for k in range(indptr[u], indptr[u + 1]):
            v = indices[k]
            if closed[v]:
                continue
            a1 = d1[u] + w1[k]
            a2 = d2[u] + w2[k]
            if _better(a1, a2, d1[v], d2[v]):
                d1[v] = a1
                d2[v] = a2
                parent[v] = u
                size = heap_push(hk, ht, hn, size, a1, 0.0, v)
    return settled


@njit(cache=True, parallel=True)
def dijkstra_trees(
    indptr: IntArray,
    indices: IntArray,
    w1: FloatArray,
    w2: FloatArray,
    sources: IntArray,
    out_parent: IntArray,
    out_d1: FloatArray,
) -> None:
    n = indptr.shape[0] - 1
    m = indices.shape[0]
    for q in prange(sources.shape[0]):
        d1 = np.empty(n)
        d2 = np.empty(n)
        parent = np.empty(n, np.int64)
        closed = np.empty(n, np.bool_)
        cap = 2 * m + 2
        hk = np.empty(cap)
        ht = np.empty(cap)
        hn = np.empty(cap, np.int64)
        dijkstra_tree(indptr, indices, w1, w2, sources[q], -1, d1, d2, parent, closed, hk, ht, hn)
        out_parent[q, :] = parent
        out_d1[q, :] = d1


# Written out, not shared: the batch tail (S, G, lens, flat, offsets, write) of every two-pass batch kernel
# (_astar_core, _swp_batch); numba takes the arrays one by one.
@njit(cache=True, parallel=True)
def trace_pairs(
    parents: IntArray,
    row_of_pair: IntArray,
    S: IntArray,
    G: IntArray,
    lens: IntArray,
    flat: IntArray,
    offsets: IntArray,
    write: bool,
) -> None:
    """Trace pair ``q`` through ``parents[row_of_pair[q]]``; two-pass (sizes, then writing)."""
    n = parents.shape[1]
    npairs = S.shape[0]
    nchunk = min(npairs, 256)
    # Written out, not shared: the chunked prange loop of every batch kernel (_astar_core, _tree,
    # _swp_batch); each thread's scratch and each pair's work differ, and a prange body cannot be passed in.
    for c in prange(nchunk):
        out = np.empty(n, np.int64)
        for q in range(c, npairs, nchunk):
            k = trace_to(parents[row_of_pair[q]], S[q], G[q], out)
            if k < 0:
                k = 0
            emit_path(flat, offsets, lens, q, out, k, write)


def batch_from_parents(parents: npt.ArrayLike, row_of_pair: npt.ArrayLike, S: IntArray, G: IntArray) -> PathBatch:
    """Paths of many pairs from per-source parent arrays."""
    if not len(S):
        return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
    P = np.ascontiguousarray(parents, np.int64)
    rows = np.ascontiguousarray(row_of_pair, np.int64)
    dummy = np.zeros(1, np.int64)
    return run_two_pass(
        lambda lens: trace_pairs(P, rows, S, G, lens, dummy, dummy, False),
        lambda flat, offsets: trace_pairs(P, rows, S, G, dummy, flat, offsets, True),
        len(S),
    )


class TreePlanner:
    """Base of planners that are a Dijkstra tree on ``(primary, secondary)`` edge weights."""

    name = "tree"

    def _setup(self, graph: WaypointGraph, costmap: CostMap, w1: npt.ArrayLike, w2: npt.ArrayLike) -> None:
        self.graph, self.costmap = graph, costmap
        self._indptr = np.ascontiguousarray(graph.indptr, np.int64)
        self._indices = np.ascontiguousarray(graph.indices, np.int64)
        self._w1 = np.ascontiguousarray(w1, np.float64)
        self._w2 = np.ascontiguousarray(w2, np.float64)
        self._work = search_scratch(graph.n_nodes, 2 * graph.n_edges + 2)
        self.last_settled = 0

    def plan_nodes(self, start: int, goal: int) -> IntArray:
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        d1, d2, parent, closed, hk, ht, hn = self._work
        self.last_settled = dijkstra_tree(
            self._indptr, self._indices, self._w1, self._w2, start, goal, d1, d2, parent, closed, hk, ht, hn
        )
        if not closed[goal]:
            raise no_path(self.graph, start, goal)
        out = np.empty(self.graph.n_nodes, np.int64)
        return out[: trace_to(parent, start, goal, out)].copy()

    def plan(self, start: int, goal: int) -> PlanResult:
        nodes = self.plan_nodes(start, goal)
        return make_result(self.graph, self.costmap, nodes, self.name, steps=self.last_settled)

    def trees(self, sources: npt.ArrayLike) -> tuple[IntArray, FloatArray]:
        """``(parent, dist)`` arrays ``(len(sources), n)`` of full trees (dist on the primary weight)."""
        src = np.ascontiguousarray(np.asarray(sources, np.int64).reshape(-1))
        n = self.graph.n_nodes
        parent = np.empty((len(src), n), np.int64)
        dist = np.empty((len(src), n))
        if len(src):
            dijkstra_trees(self._indptr, self._indices, self._w1, self._w2, src, parent, dist)
        return parent, dist

    def plan_many(self, starts: npt.ArrayLike, goals: npt.ArrayLike | None = None) -> PathBatch:
        """Paths for many pairs: one tree per distinct start, in parallel (empty path = unreachable)."""
        S, G = as_pairs(starts, goals)
        if not len(S):
            return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
        check_nodes(self.graph, S.min(), S.max(), G.min(), G.max())
        uniq, inv = np.unique(S, return_inverse=True)
        parent, _ = self.trees(uniq)
        return batch_from_parents(parent, inv, S, G)
