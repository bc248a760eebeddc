"""The binary min-heap every search planner uses (numba, inlined into its callers).

An entry is a ``(key1, key2, node)`` triple held in three parallel arrays and ordered
lexicographically: by ``key1``, then ``key2``, then the lower node id. Dijkstra and A* use one
key (``key2 = 0``): that is Python's ``heapq`` on ``(priority, node)`` tuples, so ties go to the
lower node id. D* Lite uses both keys (its ``[k1, k2]`` priority).

The heap is lazy: callers push a node again instead of decreasing its key and skip stale
entries when they pop them, so the arrays must hold every push (a caller sizes them by the
number of edges, or compacts them: :mod:`spikenav.planners._dstar_kernels`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

Keys = npt.NDArray[np.float64]
Nodes = npt.NDArray[np.int64]


@njit(cache=True, inline="always")
def _less(a1: float, a2: float, an: int, b1: float, b2: float, bn: int) -> bool:
    return a1 < b1 or (a1 == b1 and (a2 < b2 or (a2 == b2 and an < bn)))


@njit(cache=True, inline="always")
def _swap(k1: Keys, k2: Keys, nodes: Nodes, i: int, j: int) -> None:
    k1[i], k1[j] = k1[j], k1[i]
    k2[i], k2[j] = k2[j], k2[i]
    nodes[i], nodes[j] = nodes[j], nodes[i]


@njit(cache=True, inline="always")
def heap_push(k1: Keys, k2: Keys, nodes: Nodes, size: int, key1: float, key2: float, node: int) -> int:
    """Push ``(key1, key2, node)`` onto a heap of ``size`` entries; returns the new size.

    The arrays must have room for one more entry.
    """
    i = size
    k1[i] = key1
    k2[i] = key2
    nodes[i] = node
    while i > 0:
        par = (i - 1) >> 1
        if not _less(k1[i], k2[i], nodes[i], k1[par], k2[par], nodes[par]):
            break
        _swap(k1, k2, nodes, i, par)
        i = par
    return size + 1


@njit(cache=True, inline="always")
def heap_pop(k1: Keys, k2: Keys, nodes: Nodes, size: int) -> tuple[float, float, int, int]:
    """Remove the least entry of a non-empty heap; returns ``(key1, key2, node, new_size)``."""
    key1 = k1[0]
    key2 = k2[0]
    node = nodes[0]
    size -= 1
    k1[0] = k1[size]
    k2[0] = k2[size]
    nodes[0] = nodes[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        r = c + 1
        if r < size and _less(k1[r], k2[r], nodes[r], k1[c], k2[c], nodes[c]):
            c = r
        if not _less(k1[c], k2[c], nodes[c], k1[i], k2[i], nodes[i]):
            break
        _swap(k1, k2, nodes, i, c)
        i = c
    return key1, key2, node, size


@njit(cache=True, inline="always")
def pop_open(k1: Keys, k2: Keys, nodes: Nodes, size: int, closed: npt.NDArray[np.bool_]) -> tuple[int, int]:
    """Pop until an entry whose node is not ``closed`` (stale entries of the lazy heap), close it.

    Returns ``(node, new_size)``; ``node`` is -1 when the heap ran empty.
    """
    while size > 0:
        _, _, u, size = heap_pop(k1, k2, nodes, size)
        if not closed[u]:
            closed[u] = True
            return u, size
    return -1, size


@njit(cache=True, inline="always")
def reset_search(dist1: Keys, dist2: Keys, parent: Nodes, closed: npt.NDArray[np.bool_]) -> None:
    """Every node unreached: both distances infinite, no parent, not closed."""
    for i in range(parent.shape[0]):
        dist1[i] = np.inf
        dist2[i] = np.inf
        parent[i] = -1
        closed[i] = False


def search_scratch(
    n_nodes: int, heap_capacity: int
) -> tuple[Keys, Keys, Nodes, npt.NDArray[np.bool_], Keys, Keys, Nodes]:
    """Work arrays of one single-query search, in the order the search kernels take them.

    Parameters
    ----------
    n_nodes : int
        Nodes of the graph.
    heap_capacity : int
        Entries the lazy heap must hold (every push of one search).

    Returns
    -------
    tuple of ndarray
        ``(dist1, dist2, parent, closed)`` of length ``n_nodes`` and the heap's
        ``(key1, key2, node)`` of length ``heap_capacity``.
    """
    return (
        np.empty(n_nodes),
        np.empty(n_nodes),
        np.empty(n_nodes, np.int64),
        np.empty(n_nodes, np.bool_),
        np.empty(heap_capacity),
        np.empty(heap_capacity),
        np.empty(heap_capacity, np.int64),
    )
