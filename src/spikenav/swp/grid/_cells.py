"""Compiled kernels of the grid engine for per-cell delays: a wave in which every neuron is queued once.

When every in-synapse of a neuron has the same delay (``dcell[j]``, the cost of entering cell
``j``: maps imported from images), the first spike that reaches a neuron is its first-spike
time: neurons fire in time order, so a later arrival at ``j`` comes from a neuron that fired no
earlier and carries the same delay. The wave then needs no stale-entry rule, no improvement of a
queued time and no decrease-key: each neuron is put once on an intrusive list per bucket (``nxt``,
one int32 per cell, pushed at the head: last in, first out, as the block queue of
:func:`spikenav.swp.grid._kernels.gwave`), and a neighbour is tested with one load of its time,
which also holds its delay while it is unreached (``-2 - dcell``; no neuron: -2).

:func:`cwave` computes first-spike times only. Causes are read afterwards, and only where a path
needs them: :func:`goal_causes` walks the goal's tight ancestors (``t[w] + dcell[v] == t[v]``)
back in time, then sets their causes forward in time with the wave's rule (shortest route in
metres, then the lowest id), which depends on the times alone. Spike and synaptic-event counts are
those of :func:`~spikenav.swp.grid._kernels.gwave` (the tests compare all of it).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._queue import list_clear, list_push, list_take, prefetch
from spikenav.swp._trace import LENGTH_TOL_M, follow_dirs
from spikenav.swp._types import F64Array, Int, IntArray
from spikenav.swp.grid._kernels import NO_DIR

#: pdir value of a goal ancestor whose cause is not set yet (causes are 0..7 or NO_DIR).
_ANCESTOR = 254


def neighbour_counts(dcell: IntArray, off: IntArray, wp: int) -> IntArray:
    """Per padded cell, the number of neurons (``dcell > 0``) among its 8 neighbours."""
    occ = (dcell > 0).view(np.uint8)
    deg = np.zeros(len(dcell), np.uint8)
    lo, hi = wp + 1, len(dcell) - wp - 1
    if hi > lo:
        for o in off:
            deg[lo:hi] += occ[lo + o : hi + o]
    return deg


# Not shared: these parameters stand again in cplan, which passes them on (compiled kernels take
# their arrays one by one, not as a record).
@njit(cache=True, nogil=True)
def cwave(
    dcell: IntArray,
    deg: IntArray,
    off: IntArray,
    source: Int,
    goal: Int,
    mask: Int,
    t_first: IntArray,
    nxt: IntArray,
    head: IntArray,
) -> tuple[Int, Int, Int, Int]:
    """Wave from padded cell ``source`` until cell ``goal`` fires (``goal < 0``: every reachable neuron).

    ``deg[c]``: number of neurons among the 8 neighbours of cell ``c``. Leaves ``t_first[c]`` the
    first-spike time of every cell (-1: not fired by the end, or no neuron). Returns ``(goal_time,
    spikes, events, t_end)``: the goal's time (-1: not reached), the neurons fired in steps
    ``0..t_end``, and the synaptic events (deliveries arriving by ``t_end``: the goal's step, or the
    last spike's in a full wave), as the block-queue wave counts them.

    During the wave a cell that no spike has reached holds ``-2 - dcell[c]`` (``<= -3`` for a
    neuron, ``-2`` for no neuron), so one load of ``t_first[j]`` tells whether ``j`` is still to be
    reached and with which delay (``dcell`` is not read in the inner loop). While a cell fires, the
    rows around the cell two places ahead in its bucket are prefetched (on large maps the wave
    front's rows do not stay in cache from one step to the next).

    One function, over 80 lines: the wave is one loop whose state (time, list heads, counts) the
    compiler keeps in registers, and the event count after it reads the wave's own lists.
    """
    nc = t_first.shape[0]
    for c in range(nc):
        t_first[c] = -2 - np.int64(dcell[c])
    list_clear(head)
    # the offsets as scalars: LLVM must otherwise reload off[d] after every store (arrays may alias)
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    up = off[1]
    down = off[6]
    t_first[source] = 0
    list_push(head, nxt, 0, source)
    pending = 1
    t = 0
    spikes = 0
    goal_time = -1
    fired_at = np.empty(mask + 1, np.int64)  # per step (mod mask + 1): the list of neurons that fired
    while pending > 0:
        b = t & mask
        i = list_take(head, b)
        fired_at[b] = i  # each neuron is queued once: its list stays intact after it fired
        ni = nxt[i] if i >= 0 else -1
        while i >= 0:
            nni = -1
            if ni >= 0:
                nni = nxt[ni]
                if nni >= 0:
                    prefetch(t_first, nni + up)
                    prefetch(t_first, nni + down)
                    prefetch(nxt, nni)
            pending -= 1
            spikes += 1
            if i == goal:
                goal_time = t
            if goal_time < 0:
                for d in range(8):
                    j = i + offs[d]
                    v = t_first[j]
                    if v >= -2:  # reached already, or no neuron
                        continue
                    tj = t - 2 - v  # t + dcell[j]
                    t_first[j] = tj
                    list_push(head, nxt, tj & mask, j)
                    pending += 1
            i = ni
            ni = nni
        if goal_time >= 0 or pending == 0:
            break
        t += 1
    # reset what did not fire by step t; count deliveries arriving by t: a neuron that fired by
    # t - mask delivers on all its synapses in time (one pass, no branch: vectorised), one that
    # fired later on those with a short enough delay (its step's list, kept in fired_at)
    events: Int = 0
    lim = t - mask
    for c in range(nc):
        tc = t_first[c]
        ok = tc >= 0 and tc <= t
        t_first[c] = tc if ok else -1
        events += np.int64(deg[c]) if ok and tc <= lim else 0
    for tc in range(max(lim + 1, 0), t):
        c = fired_at[tc & mask]
        while c >= 0:
            for d in range(8):
                dj = np.int64(dcell[c + offs[d]])
                if dj > 0 and tc + dj <= t:
                    events += 1
            c = nxt[c]
    return goal_time, spikes, events, t


@njit(cache=True, nogil=True)
def goal_causes(
    dcell: IntArray,
    off: IntArray,
    dlen: F64Array,
    t_first: IntArray,
    source: Int,
    goal: Int,
    mask: Int,
    nxt: IntArray,
    head: IntArray,
    pdir: IntArray,
    length: F64Array,
    buf: IntArray,
) -> Int:
    """Causes (``pdir``, and route ``length`` in metres) of the goal's tight ancestors only.

    The ancestors are found back in time from ``goal`` (a bucket queue on ``nxt``/``head``, each
    cell once, marked in ``pdir``) and listed in ``buf``; then, forward in time, each takes as its
    cause the tight input with the shortest route (``dlen[d]`` per direction; empty: all equal),
    then the lowest id, as :func:`~spikenav.swp.grid._kernels.gwave` chooses among ties.
    Returns the number of ancestors (0: the goal did not fire).
    """
    tg = t_first[goal]
    if tg < 0:
        return 0
    has_len = dlen.shape[0] > 0
    list_clear(head)
    pdir[goal] = _ANCESTOR
    list_push(head, nxt, tg & mask, goal)
    pending = 1
    tau = tg
    k = 0
    while pending > 0:
        b = tau & mask
        v = list_take(head, b)
        while v >= 0:
            nv = nxt[v]
            pending -= 1
            buf[k] = v
            k += 1
            if v != source:
                tv = t_first[v] - np.int64(dcell[v])
                for d in range(8):
                    w = v - off[d]
                    if t_first[w] == tv and pdir[w] != _ANCESTOR:
                        pdir[w] = _ANCESTOR
                        list_push(head, nxt, tv & mask, w)
                        pending += 1
            v = nv
        tau -= 1
    for a in range(k - 1, -1, -1):
        v = buf[a]
        if v == source:
            pdir[v] = NO_DIR
            if has_len:
                length[v] = 0.0
            continue
        tv = t_first[v] - np.int64(dcell[v])
        best = -1
        best_d = 0
        best_len = 0.0
        for d in range(8):
            w = v - off[d]
            if t_first[w] != tv:
                continue
            lw = (length[w] + dlen[d]) if has_len else 0.0
            if best < 0:
                best, best_d, best_len = w, d, lw
            elif has_len:
                dl = lw - best_len
                if dl < -LENGTH_TOL_M or (dl <= LENGTH_TOL_M and w < best):
                    best, best_d, best_len = w, d, lw
            elif w < best:
                best, best_d = w, d
        pdir[v] = best_d
        if has_len:
            length[v] = best_len
    return k


@njit(cache=True, inline="always")
def node_of_cell(c: Int, wp: Int, cols: Int) -> Int:
    """Node id of padded cell ``c`` on a full grid (every cell a neuron)."""
    r = c // wp
    return (r - 1) * cols + (c - r * wp - 1)


# Written out, not shared: cwave's parameters, passed on to it (compiled kernels take their arrays
# one by one, not as a record).
@njit(cache=True, nogil=True)
def cplan(
    dcell: IntArray,
    deg: IntArray,
    off: IntArray,
    dlen: F64Array,
    cells: IntArray,
    node_of: IntArray,
    cols: Int,
    source: Int,
    goal: Int,
    mask: Int,
    t_first: IntArray,
    nxt: IntArray,
    head: IntArray,
    pdir: IntArray,
    length: F64Array,
    buf: IntArray,
    out: IntArray,
    times: IntArray,
) -> tuple[Int, Int, Int, Int]:
    """Wave from neuron ``source`` until neuron ``goal`` fires, then its causal path as node ids in ``out``.

    ``cells``/``node_of`` map nodes to padded cells and back; both empty: a full grid of ``cols``
    columns (node ``r * cols + c`` is cell ``(r + 1, c + 1)``). ``times`` (empty: not written)
    receives every node's first-spike time. Returns ``(count, goal_time, spikes, events)``; count 0:
    no path.
    """
    wp = cols + 2
    if cells.shape[0] > 0:
        s = cells[source]
        g = cells[goal]
    else:
        s = (source // cols + 1) * wp + source % cols + 1
        g = (goal // cols + 1) * wp + goal % cols + 1
    gt, spikes, events, _ = cwave(dcell, deg, off, s, g, mask, t_first, nxt, head)
    if times.shape[0] > 0:  # (a node whose cell replanning removed in place has no neuron: -1)
        if cells.shape[0] > 0:
            for q in range(cells.shape[0]):
                times[q] = t_first[cells[q]]
        else:
            full_times(t_first, times.shape[0] // cols, cols, times)
    if gt < 0:
        return 0, gt, spikes, events
    goal_causes(dcell, off, dlen, t_first, s, g, mask, nxt, head, pdir, length, buf)
    k = follow_dirs(pdir, off, s, g, out)
    if cells.shape[0] > 0:
        for a in range(k):
            out[a] = node_of[out[a]]
    else:
        for a in range(k):
            out[a] = node_of_cell(out[a], wp, cols)
    return k, gt, spikes, events


@njit(cache=True, nogil=True)
def full_times(t_first: IntArray, rows: Int, cols: Int, out: IntArray) -> None:
    """Per-node first-spike times of a full grid (``out[r * cols + c] = t_first[cell (r+1, c+1)]``)."""
    wp = cols + 2
    for r in range(rows):
        base = (r + 1) * wp + 1
        o = r * cols
        for c in range(cols):
            out[o + c] = t_first[base + c]
