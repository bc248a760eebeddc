"""Where a waypoint graph's nodes and edges come from: grid layouts, radius links and CSR arrays.

These are the building blocks of :class:`~spikenav.core.graph.WaypointGraph`'s constructors:
each returns plain arrays (node coordinates, edge pairs, CSR pointers), and the graph checks
and freezes them.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spikenav.core.arrays import FloatArray, IntArray
from spikenav.core.geodesy import haversine_m

#: The authors connect waypoints that are closer than this (metres).
DEFAULT_CONNECT_RADIUS_M = 7.75

#: The 8-neighbourhood (cardinal and diagonal) in (drow, dcol).
NEIGHBOURS_8 = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def grid_layout(
    keep: npt.NDArray[np.bool_], spacing_m: float, rotation_deg: float
) -> tuple[IntArray, FloatArray, IntArray, IntArray]:
    """Nodes at the kept cells of a grid, linked to their 8 neighbours.

    Node ids run row by row over the ``True`` cells of ``keep``. Row 0 is the northern edge and
    column 0 the western edge; the plane is turned counter-clockwise by ``rotation_deg`` about
    cell (0, 0). Returns ``(rowcol, xy, src, dst)``, the edges in no particular order.
    """
    rows, cols = keep.shape
    rr, cc = np.nonzero(keep)
    rowcol = np.column_stack([rr, cc]).astype(np.int64)
    theta = np.radians(rotation_deg)
    east0, north0 = cc * spacing_m, -rr * spacing_m
    xy = np.column_stack(
        [east0 * np.cos(theta) - north0 * np.sin(theta), east0 * np.sin(theta) + north0 * np.cos(theta)]
    )
    node_at = -np.ones((rows, cols), dtype=np.int64)
    node_at[rr, cc] = np.arange(len(rr))
    srcs, dsts = [], []
    for dr, dc in NEIGHBOURS_8:
        r2, c2 = rr + dr, cc + dc
        ok = (r2 >= 0) & (r2 < rows) & (c2 >= 0) & (c2 < cols)
        tgt = np.full(len(rr), -1, dtype=np.int64)
        tgt[ok] = node_at[r2[ok], c2[ok]]
        ok = tgt >= 0
        srcs.append(np.nonzero(ok)[0])
        dsts.append(tgt[ok])
    return rowcol, xy.astype(np.float64), np.concatenate(srcs).astype(np.int64), np.concatenate(dsts)


def radius_pairs(xy: FloatArray, radius_m: float) -> tuple[IntArray, IntArray]:
    """Both directions of every pair of points closer than ``radius_m``: ``(src, dst)``."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(xy).query_pairs(r=radius_m, output_type="ndarray")
    if len(pairs) and np.any(np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1) >= radius_m):
        pairs = pairs[np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1) < radius_m]
    if not len(pairs):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    src = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int64)
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]]).astype(np.int64)
    return src, dst


def csr_order(n: int, src: npt.ArrayLike, dst: npt.ArrayLike) -> IntArray:
    """The CSR order of edges ``src[k] -> dst[k]``: sorted by (source, target), parallel edges
    in the order given (CSR edge ``e`` is given edge ``order[e]``).

    Examples
    --------
    >>> csr_order(3, [2, 0, 0], [0, 2, 1]).tolist()
    [2, 1, 0]
    """
    key = np.asarray(src, np.int64) * n + np.asarray(dst, np.int64)
    return np.argsort(key, kind="stable")


def csr_from_pairs(n: int, src: npt.ArrayLike, dst: npt.ArrayLike) -> tuple[IntArray, IntArray]:
    """CSR ``(indptr, indices)`` of the edges ``src[k] -> dst[k]``, duplicates merged."""
    s = np.asarray(src, dtype=np.int64)
    d = np.asarray(dst, dtype=np.int64)
    key = np.unique(s * n + d)
    s, d = key // n, key % n
    indptr = np.concatenate([[0], np.cumsum(np.bincount(s, minlength=n))]).astype(np.int64)
    return indptr, d.astype(np.int64)


def csr_problem(n: int, indptr: IntArray, indices: IntArray, multi: bool) -> str | None:
    """Why ``(indptr, indices)`` is no CSR graph of ``n`` nodes (sorted rows; without ``multi``
    no self-loops and no parallel edges), or None when it is one.
    """
    if len(indptr) != n + 1 or indptr[0] != 0 or indptr[-1] != len(indices) or np.any(np.diff(indptr) < 0):
        return "indptr is not a valid CSR row pointer for this graph"
    if len(indices) and (indices.min() < 0 or indices.max() >= n):
        return "edge target out of range"
    src = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    if not multi and np.any(src == indices):
        return "self-loops are not allowed"
    key = src * n + indices
    if len(key) > 1 and np.any(np.diff(key) < 0):
        return "neighbours must be sorted ascending within each node"
    if not multi and len(key) > 1 and np.any(np.diff(key) == 0):
        return "neighbours must be sorted ascending within each node, without duplicates"
    return None


def csc_of(n: int, src: IntArray, dst: IntArray) -> tuple[IntArray, IntArray]:
    """The edges grouped by target: ``(in_indptr, in_edges)``, sources ascending within a target."""
    order = np.lexsort((src, dst)).astype(np.int64)
    ptr = np.concatenate([[0], np.cumsum(np.bincount(dst, minlength=n))]).astype(np.int64)
    return ptr, order


def reverse_edges(n: int, src: IntArray, dst: IntArray) -> IntArray:
    """For CSR edge ``i -> j`` the id of ``j -> i``, or -1 when there is none."""
    key = src * n + dst
    rkey = dst * n + src
    pos = np.searchsorted(key, rkey)
    pos = np.minimum(pos, max(len(key) - 1, 0))
    found = key[pos] == rkey if len(key) else np.zeros(0, bool)
    return np.where(found, pos, -1).astype(np.int64)


def least_parallel(
    n: int, src: IntArray, dst: IntArray, weights: npt.ArrayLike
) -> tuple[IntArray, IntArray, FloatArray]:
    """A multigraph's edges as ``(rows, cols, weight)`` with one entry per node pair: of parallel
    edges the least weight, self-loops dropped.
    """
    w = np.asarray(weights, dtype=np.float64)
    keep = src != dst
    key = src[keep] * n + dst[keep]
    uniq, inv = np.unique(key, return_inverse=True)
    least = np.full(len(uniq), np.inf)
    np.minimum.at(least, inv, w[keep])
    return uniq // n, uniq % n, least


def multi_csr(n: int, src: npt.ArrayLike, dst: npt.ArrayLike) -> tuple[IntArray, IntArray]:
    """A multigraph's CSR ``(indptr, indices)``: every pair kept, parallel ones in the order given."""
    order = csr_order(n, src, dst)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(np.asarray(src, np.int64), minlength=n))])
    return indptr.astype(np.int64), np.asarray(dst, np.int64)[order]


def least_weight_steps(
    indptr: IntArray, indices: IntArray, nodes: npt.ArrayLike, edges: IntArray, weights: npt.ArrayLike
) -> IntArray:
    """For each step ``nodes[k] -> nodes[k+1]`` along ``edges``, of its parallel edges the one of
    least weight (ties: the lowest edge id).
    """
    steps, w, at = edges.copy(), np.asarray(weights), np.asarray(nodes)
    for k, e in enumerate(edges):
        hi = int(indptr[at[k] + 1])
        run = e + int(np.searchsorted(indices[e:hi], indices[e], side="right"))
        steps[k] = e + int(np.argmin(w[e:run]))
    return steps


def edge_lengths(xy: FloatArray, latlon: FloatArray | None, src: IntArray, dst: IntArray) -> FloatArray:
    """Each edge's length in metres: haversine with geodetic coordinates, else planar."""
    if latlon is not None:
        return haversine_m(latlon[src, 0], latlon[src, 1], latlon[dst, 0], latlon[dst, 1])
    planar: FloatArray = np.linalg.norm(xy[dst] - xy[src], axis=1)
    return planar


def nearest_rows(rowcol: IntArray, rc: tuple[int, int], k: int) -> IntArray:
    """Ids of the ``k`` nodes nearest to grid cell ``rc`` (row/column distance, ties: lower id)."""
    d = np.hypot(rowcol[:, 0] - int(rc[0]), rowcol[:, 1] - int(rc[1]))
    nearest: IntArray = np.lexsort((np.arange(len(rowcol)), d))[:k]
    return nearest
