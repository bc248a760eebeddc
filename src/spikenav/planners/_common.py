"""Shared pieces of the planners: path batches, path tracing and scoring (numba).

Nothing here is a planner; the module name starts with an underscore so that it is clearly
internal (the registry imports it like any other module, which is harmless). The heap is
:mod:`spikenav.planners._heap`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.core.arrays import BoolArray, FloatArray, IntArray
from spikenav.core.errors import NoPathError
from spikenav.core.graph import GraphError, WaypointGraph
from spikenav.core.layers import CostMap


@njit(cache=True, inline="always")
def emit_path(flat: IntArray, offsets: IntArray, lens: IntArray, q: int, out: IntArray, k: int, write: bool) -> None:
    """Two-pass batch output: the count pass stores pair ``q``'s path length, the write pass copies
    its ``k`` nodes from ``out`` into ``flat`` at ``offsets[q]``.
    """
    if write:
        a = offsets[q]
        for i in range(k):
            flat[a + i] = out[i]
    else:
        lens[q] = k


@njit(cache=True)
def trace_to(parent: IntArray, source: int, goal: int, out: IntArray) -> int:
    """Follow ``parent`` from ``goal`` to ``source`` into ``out`` (start first).

    Returns the number of nodes, or -1 when the chain breaks (goal not reached).
    """
    n = parent.shape[0]
    k = 0
    i = goal
    while True:
        if k >= n or i < 0:
            return -1
        out[k] = i
        k += 1
        if i == source:
            break
        i = parent[i]
    for a in range(k // 2):
        tmp = out[a]
        out[a] = out[k - 1 - a]
        out[k - 1 - a] = tmp
    return k


@njit(cache=True)
def find_edge(indptr: IntArray, indices: IntArray, u: int, v: int) -> int:
    """Id of the edge ``u -> v`` (binary search in ``u``'s sorted row), or -1 if there is none."""
    lo: int = indptr[u]
    hi: int = indptr[u + 1]
    while lo < hi:
        mid = (lo + hi) >> 1
        if indices[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    if lo < indptr[u + 1] and indices[lo] == v:
        return lo
    return -1


@njit(cache=True)
def score_batch(
    indptr: IntArray,
    indices: IntArray,
    flat: IntArray,
    offsets: IntArray,
    elen: FloatArray,
    values: FloatArray,
    delays: IntArray,
    out_len: FloatArray,
    out_cost: FloatArray,
    out_delay: IntArray,
) -> None:
    for q in range(offsets.shape[0] - 1):
        a = offsets[q]
        b = offsets[q + 1]
        L = 0.0
        C = 0.0
        D = 0
        if b - a <= 0:
            out_len[q] = np.nan
            out_cost[q] = np.nan
            out_delay[q] = -1
            continue
        for k in range(a, b - 1):
            e = find_edge(indptr, indices, flat[k], flat[k + 1])
            L += elen[e]
            C += values[e]
            D += delays[e]
        out_len[q] = L
        out_cost[q] = C
        out_delay[q] = D


# ---------------------------------------------------------------------------- batches
@dataclass
class PathBatch:
    """Many node paths in one flat array: path ``q`` is ``flat[offsets[q]:offsets[q+1]]``.

    An empty path (``offsets[q] == offsets[q+1]``) means no path was found.
    """

    flat: IntArray
    offsets: IntArray

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, q: int) -> IntArray:
        return self.flat[self.offsets[q] : self.offsets[q + 1]]

    def paths(self) -> list[IntArray]:
        return [self[q] for q in range(len(self))]

    @property
    def found(self) -> BoolArray:
        mask: BoolArray = np.diff(self.offsets) > 0
        return mask

    def score(self, graph: WaypointGraph, costmap: CostMap) -> dict[str, FloatArray | IntArray]:
        """Per-path ``length_m``, ``normalized_cost`` (float values) and ``delay_cost`` (NaN/-1: no path)."""
        m = len(self)
        out_len, out_cost, out_delay = np.empty(m), np.empty(m), np.empty(m, np.int64)
        score_batch(
            graph.indptr,
            graph.indices,
            np.ascontiguousarray(self.flat, np.int64),
            np.ascontiguousarray(self.offsets, np.int64),
            np.ascontiguousarray(graph.edge_length_m, np.float64),
            np.ascontiguousarray(costmap.values, np.float64),
            np.ascontiguousarray(costmap.delays, np.int64),
            out_len,
            out_cost,
            out_delay,
        )
        return {"length_m": out_len, "normalized_cost": out_cost, "delay_cost": out_delay}

    @classmethod
    def from_paths(cls, paths: Sequence[Sequence[int] | IntArray]) -> PathBatch:
        lens = np.array([len(p) for p in paths], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
        flat = (
            np.concatenate([np.asarray(p, np.int64) for p in paths])
            if len(paths) and lens.sum()
            else np.zeros(0, np.int64)
        )
        return cls(flat, offsets)


def as_pairs(starts: npt.ArrayLike, goals: npt.ArrayLike | None = None) -> tuple[IntArray, IntArray]:
    """``(starts, goals)`` int64 arrays from two sequences or one ``(m, 2)`` array of pairs."""
    if goals is None:
        pairs = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
        return np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
    s = np.ascontiguousarray(np.asarray(starts, dtype=np.int64).reshape(-1))
    g = np.ascontiguousarray(np.asarray(goals, dtype=np.int64).reshape(-1))
    if s.shape != g.shape:
        raise ValueError("starts and goals differ in length")
    return s, g


def check_nodes(graph: WaypointGraph, *nodes: int | np.integer[Any]) -> None:
    for v in nodes:
        if not 0 <= int(v) < graph.n_nodes:
            raise GraphError(f"node id {v} out of range (graph has {graph.n_nodes} nodes)")


def no_path(graph: WaypointGraph, start: int, goal: int) -> NoPathError:
    return NoPathError(f"no path from {graph.cell(start)} to {graph.cell(goal)}")


def run_two_pass(
    kernel_lengths: Callable[[IntArray], object], kernel_write: Callable[[IntArray, IntArray], object], npairs: int
) -> PathBatch:
    """Run a path kernel twice: once for the path sizes, once writing into the exact buffer."""
    lens = np.zeros(npairs, np.int64)
    kernel_lengths(lens)
    offsets = np.concatenate([[0], np.cumsum(np.maximum(lens, 0))]).astype(np.int64)
    flat = np.empty(int(offsets[-1]), np.int64)
    kernel_write(flat, offsets)
    return PathBatch(flat, offsets)


def group_by_start(starts: npt.ArrayLike) -> tuple[IntArray, IntArray]:
    """Unique starts and, for each pair, the index of its start in that array."""
    uniq, inv = np.unique(starts, return_inverse=True)
    return uniq.astype(np.int64), inv.astype(np.int64)


def csr_both_ways(graph: WaypointGraph) -> tuple[IntArray, IntArray, IntArray, IntArray, IntArray]:
    """A graph's out- and in-edge arrays as contiguous int64, in the order the kernels take them.

    Parameters
    ----------
    graph : WaypointGraph

    Returns
    -------
    tuple of ndarray
        ``(indptr, indices, in_indptr, in_edges, edge_src)``: out-edges as CSR, in-edges as
        ids into them per target node, and each edge's source node.
    """
    arrays = (graph.indptr, graph.indices, graph.in_indptr, graph.in_edges, graph.edge_src)
    indptr, indices, in_indptr, in_edges, edge_src = (np.ascontiguousarray(a, np.int64) for a in arrays)
    return indptr, indices, in_indptr, in_edges, edge_src
