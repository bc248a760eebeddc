"""Compiled per-source sums over a shortest-path tree: the kernels of :mod:`spikenav.paper.exhaustive`."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.planners._common import find_edge

#: Columns of a per-source row.
COLUMNS = (
    "count",
    "sum_length_m",
    "sum_normalized_cost",
    "sum_delay_cost",
    "sum_length_m_sq",
    "sum_normalized_cost_sq",
    "unreachable",
)


@njit(cache=True)
def source_sums(
    indptr, indices, rowcol, elen, values, delays, source, parent, reached, mgd, accL, accC, accD, done, stack, out
):
    """Fill ``out`` (one row of :data:`COLUMNS`) with the sums over the targets of ``source``'s tree.

    ``parent`` is the tree (``parent[v]``: the node before ``v``), ``reached`` the nodes in it;
    targets at Chebyshev distance below ``mgd`` are left out. Each node's length, value and delay
    sums are accumulated root to leaf, adding the edges in path order (as ``PathBatch.score``);
    ``accL``, ``accC``, ``accD``, ``done`` and ``stack`` are scratch arrays of ``n`` entries.
    """
    n = indptr.shape[0] - 1
    for v in range(n):
        done[v] = False
    done[source] = True
    accL[source] = 0.0
    accC[source] = 0.0
    accD[source] = 0
    for v in range(n):
        if done[v] or not reached[v]:
            continue
        k = 0
        u = v
        while not done[u]:  # climb to a node already summed, then unwind down the tree
            stack[k] = u
            k += 1
            u = parent[u]
        while k > 0:
            k -= 1
            w = stack[k]
            p = parent[w]
            e = find_edge(indptr, indices, p, w)
            accL[w] = accL[p] + elen[e]
            accC[w] = accC[p] + values[e]
            accD[w] = accD[p] + delays[e]
            done[w] = True
    count = 0
    unreachable = 0
    sL = 0.0
    sC = 0.0
    sD = 0.0
    sL2 = 0.0
    sC2 = 0.0
    r0 = rowcol[source, 0]
    c0 = rowcol[source, 1]
    for t in range(n):
        if max(abs(rowcol[t, 0] - r0), abs(rowcol[t, 1] - c0)) < mgd:
            continue
        if not reached[t]:
            unreachable += 1
            continue
        count += 1
        sL += accL[t]
        sC += accC[t]
        sD += accD[t]
        sL2 += accL[t] * accL[t]
        sC2 += accC[t] * accC[t]
    out[0] = count
    out[1] = sL
    out[2] = sC
    out[3] = sD
    out[4] = sL2
    out[5] = sC2
    out[6] = unreachable


@njit(cache=True, parallel=True)
def chunk_sums(indptr, indices, rowcol, elen, values, delays, sources, parents, reached, mgd, out):
    """Fill ``out[q]`` with :func:`source_sums` of ``sources[q]`` (tree ``parents[q]``), in parallel over the sources."""
    n = indptr.shape[0] - 1
    for q in prange(sources.shape[0]):
        accL = np.empty(n)
        accC = np.empty(n)
        accD = np.empty(n, np.int64)
        done = np.empty(n, np.bool_)
        stack = np.empty(n, np.int64)
        source_sums(
            indptr,
            indices,
            rowcol,
            elen,
            values,
            delays,
            sources[q],
            parents[q],
            reached[q],
            mgd,
            accL,
            accC,
            accD,
            done,
            stack,
            out[q],
        )
