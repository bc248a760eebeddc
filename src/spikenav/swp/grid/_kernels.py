"""Compiled kernels of the grid-native SWP engine: the wave walks the 8-neighbourhood in place.

On a raster map a neuron's synapses follow from its cell index, so no CSR is stored. Cells are
numbered in a grid padded by one ring of empty cells (``Wp = cols + 2``), so the 8 neighbours
of cell ``i`` are ``i + off[d]`` without bounds checks. A synapse's delay is either

* per target cell (``dcell[j]``, 0 = no neuron at ``j``): every neuron's in-synapses share
  its delay, the cost of entering it (maps imported from images); or
* per source cell and direction (``ddir[8 * i + d]``, 0 = no synapse), when in-synapses of
  one neuron differ (``dcell`` is then empty).

The queue, the stale-entry rule, the LIFO order inside a bucket and the causal tie-break are
those of :func:`spikenav.swp.event._kernels.event_wave`, and neighbours are visited in ascending cell
order (= ascending node id), so first-spike times, causes and spike counts are the same as the
CSR engine's. A cause is stored as the direction it came from (one byte per cell, 255: none).
Synaptic events (deliveries up to the goal's step, see :mod:`spikenav.swp.neurocost`) are
counted per arrival step in a ring of ``mask + 1`` counters while the wave runs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._queue import BLOCK_LOG, BLOCK_MASK, block_queue_start
from spikenav.swp._trace import LENGTH_TOL_M, follow_dirs
from spikenav.swp._types import F64Array, Int, IntArray

NO_DIR = 255


# Not shared: these parameters stand again in gplan, which passes them on (compiled kernels take
# their arrays one by one, not as a record).
@njit(cache=True, nogil=True)
def gwave(
    dcell: IntArray,
    ddir: IntArray,
    off: IntArray,
    dlen: F64Array,
    cells: IntArray,
    source: Int,
    goal: Int,
    mask: Int,
    unreached: Int,
    t_first: IntArray,
    pdir: IntArray,
    length: F64Array,
    pool: IntArray,
    link: IntArray,
    tail: IntArray,
    ring: IntArray,
    causes: bool,
) -> tuple[Int, Int, Int]:
    """Bucket-queue wave on the padded grid. ``goal < 0``: full wave.

    ``cells`` lists the padded index of every neuron (ascending); ``dlen[d]`` is the length of
    a step in direction ``d`` (empty: no lengths, ties go to the lowest id). With
    ``causes=False`` neither ``pdir`` nor ``length`` is touched (first-spike times only).
    Returns ``(goal_time, spikes, events)``; ``spikes < 0``: the block pool was too small.

    One function, over 80 lines: the wave is one loop whose state (time, queue scalars, counts)
    the compiler keeps in registers. The block queue's push and pop are written out, as in
    :func:`spikenav.swp.event._kernels.event_wave` and for the same reason (inlined helpers taking the
    queue's arrays cost reference counting on every push).
    """
    n = t_first.shape[0]
    nb = mask + 1
    nblocks = link.shape[0]
    has_len = dlen.shape[0] > 0 and causes
    percell = dcell.shape[0] > 0
    for q in range(cells.shape[0]):
        t_first[cells[q]] = unreached
    b: Int  # a bucket: a range index here, ``t & mask`` in the wave
    for b in range(nb):
        ring[b] = 0
    t_first[source] = 0
    if causes:
        pdir[source] = NO_DIR
    if has_len:
        length[source] = 0.0
    nused, free_head, pending = block_queue_start(pool, link, tail, source)
    t = 0
    spikes = 0
    events: Int = 0
    goal_time = -1
    while pending > 0:
        b = t & mask
        events += ring[b]
        ring[b] = 0
        p = tail[b]
        if p > 0:
            tail[b] = 0
            # Written out, not shared: the block queue's pop (as its push below); a helper taking
            # the queue's arrays, inlined here, costs reference counting per call (2-3x measured).
            while p > 0:
                blk = (p - 1) >> BLOCK_LOG
                first = blk << BLOCK_LOG
                prev = link[blk]
                pending -= p - first
                for q in range(p - 1, first - 1, -1):
                    i = pool[q]
                    if t_first[i] != t:
                        continue
                    spikes += 1
                    if i == goal:
                        goal_time = t
                    if goal_time >= 0:
                        continue
                    li = length[i] if has_len else 0.0
                    for d in range(8):
                        j = i + off[d]
                        if percell:
                            dd = np.int64(dcell[j])
                        else:
                            dd = np.int64(ddir[8 * i + d])
                        if dd == 0:
                            continue
                        tj = t + dd
                        ring[tj & mask] += 1
                        tt = t_first[j]
                        if tj > tt:
                            continue
                        if not causes:
                            if tj == tt:
                                continue
                        elif tj == tt:
                            par = j - off[pdir[j]]
                            if has_len:
                                lj = li + dlen[d]
                                dl = lj - length[j]
                                if dl < -LENGTH_TOL_M or (dl <= LENGTH_TOL_M and i < par):
                                    pdir[j] = d
                                    length[j] = lj
                            elif i < par:
                                pdir[j] = d
                            continue
                        t_first[j] = tj
                        if causes:
                            pdir[j] = d
                            if has_len:
                                length[j] = li + dlen[d]
                        bj = tj & mask
                        pj = tail[bj]
                        # Written out, not shared: the block queue's push (see the pop above).
                        if (pj & BLOCK_MASK) == 0:
                            if free_head >= 0:
                                nbk = free_head
                                free_head = link[nbk]
                            elif nused < nblocks:
                                nbk = nused
                                nused += 1
                            else:
                                return goal_time, -1, 0
                            link[nbk] = ((pj - 1) >> BLOCK_LOG) if pj > 0 else -1
                            pj = nbk << BLOCK_LOG
                        pool[pj] = j
                        tail[bj] = pj + 1
                        pending += 1
                link[blk] = free_head
                free_head = blk
                p = ((prev + 1) << BLOCK_LOG) if prev >= 0 else 0
        if goal_time >= 0:
            break
        t += 1
    for q in range(cells.shape[0]):
        c = cells[q]
        tc = t_first[c]
        if tc > t:
            if causes and tc == unreached:
                pdir[c] = NO_DIR
            t_first[c] = -1
    if n == 0:
        return -1, 0, 0
    return goal_time, spikes, events


@njit(cache=True)
def gather_times(t_first: IntArray, cells: IntArray, out: IntArray) -> None:
    """Per-neuron first-spike times (``out[q] = t_first[cells[q]]``)."""
    for q in range(cells.shape[0]):
        out[q] = t_first[cells[q]]


@njit(cache=True)
def edge_ids(indptr: IntArray, indices: IntArray, nodes: IntArray, out: IntArray) -> None:
    """CSR edge id of each step ``nodes[k] -> nodes[k + 1]`` (-1 when there is no such edge)."""
    for k in range(nodes.shape[0] - 1):
        a = nodes[k]
        b = nodes[k + 1]
        out[k] = -1
        for e in range(indptr[a], indptr[a + 1]):
            if indices[e] == b:
                out[k] = e
                break


# Written out, not shared: gwave's parameters, passed on to it (compiled kernels take their arrays
# one by one, not as a record).
@njit(cache=True, nogil=True)
def gplan(
    dcell: IntArray,
    ddir: IntArray,
    off: IntArray,
    dlen: F64Array,
    cells: IntArray,
    node_of: IntArray,
    source: Int,
    goal: Int,
    mask: Int,
    unreached: Int,
    t_first: IntArray,
    pdir: IntArray,
    length: F64Array,
    pool: IntArray,
    link: IntArray,
    tail: IntArray,
    ring: IntArray,
    out: IntArray,
) -> tuple[Int, Int, Int, Int]:
    """Wave from neuron ``source`` until neuron ``goal`` fires, then its causal path as node ids in ``out``.

    Returns ``(count, goal_time, spikes, events)``; count 0: no path, -1: the pool was too small.
    """
    gt, spikes, events = gwave(
        dcell,
        ddir,
        off,
        dlen,
        cells,
        cells[source],
        cells[goal],
        mask,
        unreached,
        t_first,
        pdir,
        length,
        pool,
        link,
        tail,
        ring,
        True,
    )
    if spikes < 0:
        return -1, gt, spikes, events
    if gt < 0:
        return 0, gt, spikes, events
    k = follow_dirs(pdir, off, cells[source], cells[goal], out)
    for a in range(k):
        out[a] = node_of[out[a]]
    return k, gt, spikes, events


@njit(cache=True, nogil=True)
def scan_grid_edges(
    indptr: IntArray,
    indices: IntArray,
    cells: IntArray,
    delays: IntArray,
    off: IntArray,
    n_cells: Int,
    per_cell: IntArray,
    dirs: IntArray,
) -> tuple[bool, bool]:
    """Tell, in one pass over a CSR graph whose nodes sit at padded ``cells`` (ascending), whether it is a grid model.

    Writes each edge's direction (index into ``off``) into ``dirs`` and, per target cell, the delay
    of entering it into ``per_cell`` (int64, zeros on entry). Returns ``(grid, per_cell_delays)``:
    ``grid`` false when an edge joins two cells that are not 8-neighbours; ``per_cell_delays``
    true when every in-edge of a cell has the same delay and every pair of 8-neighbouring nodes
    is joined (both ways), so that one delay per cell describes the graph exactly.
    """
    n = cells.shape[0]
    seen = np.zeros(n_cells, np.uint8)
    for q in range(n):
        seen[cells[q]] = 1
    same = True
    for u in range(n):
        cu = cells[u]
        for e in range(indptr[u], indptr[u + 1]):
            cv = cells[indices[e]]
            dc = cv - cu
            k = -1
            for kk in range(8):
                if dc == off[kk]:
                    k = kk
            if k < 0:
                return False, False
            dirs[e] = k
            if seen[cv] == 1:
                per_cell[cv] = delays[e]
                seen[cv] = 2
            elif per_cell[cv] != delays[e]:
                same = False
    pairs = 0  # ordered pairs of 8-neighbouring nodes (the padded ring has none)
    for u in range(n):
        cu = cells[u]
        for kk in range(8):
            if seen[cu + off[kk]] > 0:
                pairs += 1
    return True, same and pairs == indices.shape[0]


@njit(cache=True, nogil=True)
def affine_residual(rowcol: IntArray, xy: F64Array, coef: F64Array) -> float:
    """Largest deviation of ``xy`` from ``r * coef[0] + c * coef[1] + coef[2]`` (either coordinate)."""
    worst = 0.0
    for q in range(rowcol.shape[0]):
        r = np.float64(rowcol[q, 0])
        c = np.float64(rowcol[q, 1])
        for a in range(2):
            dv = abs(r * coef[0, a] + c * coef[1, a] + coef[2, a] - xy[q, a])
            if dv > worst:
                worst = dv
    return worst
