"""Delay changes of incremental replanning: checked and translated to padded cells in one
compiled call (:func:`prepare`), and applied to one cell (:func:`set_delay`, shared by the
repairs of :mod:`spikenav.swp.replan._kernels` and :mod:`spikenav.swp.replan._goal_kernels`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._types import Int, IntArray


@njit(cache=True, inline="always")
def set_delay(dcell: IntArray, deg: IntArray, off: IntArray, v: Int, new: Int) -> None:
    """``dcell[v] = new``, keeping the neighbour counts when a neuron appears or disappears."""
    if (dcell[v] > 0) != (new > 0):
        step = 1 if new > 0 else -1
        for d in range(8):
            deg[v + off[d]] += step
    dcell[v] = new


@njit(cache=True)
def prepare(
    nodes: IntArray,
    delays: IntArray,
    n_nodes: Int,
    cells: IntArray,
    cols: Int,
    top: Int,
    source: Int,
    hd: IntArray,
    hgoal: Int,
    out_cells: IntArray,
    out_delays: IntArray,
    drop_cells: IntArray,
    drop_delays: IntArray,
) -> tuple[Int, Int, Int, Int]:
    """Check and translate a change in one compiled call (a dozen numpy calls cost more than a repair).

    ``nodes`` (node ids) get ``delays`` (one each, or one for all): their padded cells (``cells``
    per node, or empty: a full grid of ``cols`` columns) go to ``out_cells``/``out_delays``, the
    last change of a cell winning, in the order given. With ``hd`` (not empty: the heuristic's
    delays of a goal-directed replanner), the changes that fall below them (0 there: no neuron) go
    to ``drop_cells``/``drop_delays`` too, except at cell ``hgoal``. Returns ``(m, n_drops,
    max_delay, error)``; error 1: a node out of range, 2: a delay outside ``0..top``, 3: the
    source removed.
    """
    m = nodes.shape[0]
    one = delays.shape[0] == 1
    maxd = 0
    for k in range(m):
        q = nodes[k]
        if q < 0 or q >= n_nodes:
            return 0, 0, 0, 1
        d = delays[0] if one else delays[k]
        if d < 0 or d > top:
            return 0, 0, 0, 2
        maxd = max(maxd, d)
        out_cells[k] = cells[q] if cells.shape[0] > 0 else (q // cols + 1) * (cols + 2) + q % cols + 1
        out_delays[k] = d
    if m > 1:  # the last change of a cell wins (a stable sort: equal cells stay in the given order)
        order = np.argsort(out_cells[:m], kind="mergesort")
        keep = np.zeros(m, np.bool_)
        for a in range(m):
            if a == m - 1 or out_cells[order[a + 1]] != out_cells[order[a]]:
                keep[order[a]] = True
        j = 0
        for k in range(m):
            if keep[k]:
                out_cells[j] = out_cells[k]
                out_delays[j] = out_delays[k]
                j += 1
        m = j
    nd = 0
    for k in range(m):
        c = out_cells[k]
        d = out_delays[k]
        if c == source and d == 0:
            return 0, 0, 0, 3
        if hd.shape[0] > 0 and d > 0 and c != hgoal and (hd[c] == 0 or d < hd[c]):
            drop_cells[nd] = c
            drop_delays[nd] = d
            nd += 1
    return m, nd, maxd, 0
