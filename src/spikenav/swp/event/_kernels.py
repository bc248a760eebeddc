"""Compiled (numba) kernels of the event-driven SWP engine: the bucket-queue wave on a CSR network.

See :mod:`spikenav.swp.event.engine` for the model and the public entry points; the queue is
the block queue of :mod:`spikenav.swp._queue`, its work arrays a
:class:`~spikenav.swp.event.engine.Workspace`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._queue import BLOCK_LOG, BLOCK_MASK, UNREACHED, block_queue_start, prefetch, queue_blocks
from spikenav.swp._trace import LENGTH_TOL_M, follow_parents
from spikenav.swp._types import F64Array, I64Array, Int, IntArray

#: First-spike time of a neuron that never fired.
NO_TIME = -1


# Not shared: these parameters stand again in event_plan and fastplan's _fast, which pass them on
# (compiled kernels take their arrays one by one, not as a record).
@njit(cache=True, nogil=True)
def event_wave(
    indptr: IntArray,
    indices: IntArray,
    delays: IntArray | None,
    shift: Int,
    elen: F64Array,
    source: Int,
    goal: Int,
    mask: Int,
    t_first: IntArray,
    parent: IntArray,
    length: F64Array,
    pool: IntArray,
    link: IntArray,
    tail: IntArray,
) -> tuple[Int, Int, Int]:
    """Core bucket-queue wave. ``goal < 0`` runs a full wave. Returns (goal_time, spikes, last_time).

    Synapse ``k`` goes to ``indices[k]`` with delay ``delays[k]``; with ``delays=None`` the
    synapses are packed, ``indices[k] = (target << shift) | delay`` (one array to stream
    instead of two: see :class:`PathQuery`). ``shift`` is ignored when ``delays`` is given.

    ``spikes < 0`` means the queue's block pool (``link``) was too small: the results are
    invalid; run again with a larger pool (:meth:`Workspace.grow`).

    Work arrays are overwritten; they are passed in so repeated queries allocate nothing.
    ``t_first`` doubles as the tentative arrival time while a neuron waits in a bucket
    (:data:`UNREACHED`: no spike on its way). There are ``mask + 1`` buckets (a power of two
    above the largest delay, so a bucket only ever holds one arrival time: ``t & mask``). Each
    bucket is a stack of contiguous blocks of :data:`_BLOCK` neuron ids in ``pool``; ``tail[b]``
    is one past its last entry (0: empty), ``link`` chains a bucket's blocks (and the free
    blocks). A neuron whose arrival time improves is pushed again and its old entry is skipped
    when popped (its time no longer matches). Buckets are popped last in, first out: the same
    order as a linked-list bucket whose neurons are moved on improvement, so the causes chosen
    among equally good candidates are those of that queue.

    One function, over 80 lines: the wave is one loop whose state (time, queue scalars, counts)
    the compiler keeps in registers. The queue's push and pop are written out here, not the
    inlined operations of :mod:`spikenav.swp._queue`: in this loop those cost reference counting
    of the queue's arrays on every push (measured: 100 queries on a 60 x 60 grid took 2.5-3x as
    long). The two synapse loops (with and without route lengths) are written out each because a
    test inside the innermost loop costs more than the duplication.
    """
    n = t_first.shape[0]
    nblocks = link.shape[0]
    has_len = elen.shape[0] > 0  # no lengths: every route counts as equally long
    dmask = (1 << shift) - 1
    for i in range(n):
        t_first[i] = UNREACHED
    t_first[source] = 0
    parent[source] = -1
    length[source] = 0.0
    # blocks ever handed out, freed blocks (chained through link), entries waiting (stale ones included)
    nused, free_head, pending = block_queue_start(pool, link, tail, source)
    t = 0
    spikes = 0
    goal_time = -1
    while pending > 0:
        b = t & mask
        p = tail[b]
        if p > 0:
            tail[b] = 0  # delays >= 1: nothing is pushed into the bucket being popped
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
                        continue  # stale entry: i was queued again for an earlier time
                    spikes += 1
                    if i == goal:
                        goal_time = t
                    if goal_time >= 0:
                        continue
                    if has_len:
                        # Written out, not shared: this loop and the one without lengths below differ
                        # in the tie-break only; one loop testing has_len per synapse costs more.
                        li = length[i]
                        for k in range(indptr[i], indptr[i + 1]):
                            if delays is None:  # packed synapses: (target << shift) | delay
                                e = np.int64(indices[k])
                                j = e >> shift
                                tj = t + (e & dmask)
                            else:
                                j = indices[k]
                                tj = t + delays[k]
                            tt = t_first[j]
                            if tj > tt:
                                continue  # includes every neuron that already fired (tt <= t)
                            lj = li + elen[k]
                            if tj == tt:
                                d = lj - length[j]
                                if d < -LENGTH_TOL_M or (d <= LENGTH_TOL_M and i < parent[j]):
                                    parent[j] = i
                                    length[j] = lj
                                continue
                            if tt == UNREACHED:
                                # j fires in a few steps: start fetching its synapses now.
                                kj = indptr[j]
                                prefetch(indices, kj)
                                if delays is not None:
                                    prefetch(delays, kj)
                                prefetch(elen, kj)
                            t_first[j] = tj
                            parent[j] = i
                            length[j] = lj
                            bj = tj & mask
                            pj = tail[bj]
                            # Written out, not shared: the block queue's push (see the pop above).
                            if (pj & BLOCK_MASK) == 0:  # empty bucket or full block: take a block
                                if free_head >= 0:
                                    nbk = free_head
                                    free_head = link[nbk]
                                elif nused < nblocks:
                                    nbk = nused
                                    nused += 1
                                else:
                                    return goal_time, -1, t
                                link[nbk] = ((pj - 1) >> BLOCK_LOG) if pj > 0 else -1
                                pj = nbk << BLOCK_LOG
                            pool[pj] = j
                            tail[bj] = pj + 1
                            pending += 1
                        continue
                    # No lengths: every route is equally long (0 m), ties go to the lowest id;
                    # ``length`` is not touched here (zeroed once at the end).
                    # Written out, not shared: the loop with lengths above, but for the tie-break.
                    for k in range(indptr[i], indptr[i + 1]):
                        if delays is None:  # packed synapses: (target << shift) | delay
                            e = np.int64(indices[k])
                            j = e >> shift
                            tj = t + (e & dmask)
                        else:
                            j = indices[k]
                            tj = t + delays[k]
                        tt = t_first[j]
                        if tj > tt:
                            continue
                        if tj == tt:
                            if i < parent[j]:
                                parent[j] = i
                            continue
                        if tt == UNREACHED:
                            kj = indptr[j]
                            prefetch(indices, kj)
                            if delays is not None:
                                prefetch(delays, kj)
                        t_first[j] = tj
                        parent[j] = i
                        bj = tj & mask
                        pj = tail[bj]
                        # Written out, not shared: the block queue's push (see the pop above).
                        if (pj & BLOCK_MASK) == 0:  # empty bucket or full block: take a block
                            if free_head >= 0:
                                nbk = free_head
                                free_head = link[nbk]
                            elif nused < nblocks:
                                nbk = nused
                                nused += 1
                            else:
                                return goal_time, -1, t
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
    # Neurons that never fired: no first-spike time; those never reached: no cause.
    for i in range(n):
        ti = t_first[i]
        if ti > t:
            if ti == UNREACHED:
                parent[i] = -1
            t_first[i] = NO_TIME
        if not has_len:
            length[i] = 0.0
    return goal_time, spikes, t


@njit(cache=True, nogil=True)
def event_wave_times(
    indptr: IntArray,
    indices: IntArray,
    delays: IntArray | None,
    shift: int,
    source: int,
    mask: int,
    t_first: I64Array,
    pool: IntArray,
    link: IntArray,
    tail: IntArray,
) -> tuple[int, int]:
    """Full wave that records first-spike times only (no causes, no route lengths).

    Synapses (``indices``, ``delays``, ``shift``) and queue as in :func:`event_wave`.
    Returns (spikes, last_time); ``spikes < 0``: pool too small.
    """
    n = t_first.shape[0]
    nblocks = link.shape[0]
    dmask = (1 << shift) - 1
    for i in range(n):
        t_first[i] = UNREACHED
    t_first[source] = 0
    nused, free_head, pending = block_queue_start(pool, link, tail, source)
    t = 0
    spikes = 0
    while pending > 0:
        b = t & mask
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
                    # Written out, not shared: event_wave's synapse loop without causes (its own loop: no
                    # test per synapse for what this wave does not record).
                    for k in range(indptr[i], indptr[i + 1]):
                        if delays is None:  # packed synapses: (target << shift) | delay
                            e = np.int64(indices[k])
                            j = e >> shift
                            tj = t + (e & dmask)
                        else:
                            j = indices[k]
                            tj = t + delays[k]
                        tt = t_first[j]
                        if tj >= tt:
                            continue
                        if tt == UNREACHED:
                            kj = indptr[j]
                            prefetch(indices, kj)
                            if delays is not None:
                                prefetch(delays, kj)
                        t_first[j] = tj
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
                                return -1, t
                            link[nbk] = ((pj - 1) >> BLOCK_LOG) if pj > 0 else -1
                            pj = nbk << BLOCK_LOG
                        pool[pj] = j
                        tail[bj] = pj + 1
                        pending += 1
                link[blk] = free_head
                free_head = blk
                p = ((prev + 1) << BLOCK_LOG) if prev >= 0 else 0
        t += 1
    for i in range(n):
        if t_first[i] == UNREACHED:
            t_first[i] = NO_TIME
    return spikes, t


@njit(cache=True, nogil=True)
def event_full_wave(
    indptr: IntArray,
    indices: IntArray,
    delays: IntArray | None,
    shift: int,
    elen: F64Array,
    source: int,
    mask: int,
    t_first: I64Array,
    parent: I64Array,
    length: F64Array,
) -> Int:
    """:func:`event_wave` (full) with its own queue, enlarged until it suffices (for parallel kernels)."""
    n = t_first.shape[0]
    nblocks = queue_blocks(n, mask)
    tail = np.empty(mask + 1, np.int64)
    while True:
        pool = np.empty(nblocks << BLOCK_LOG, indices.dtype)
        link = np.empty(nblocks, np.int64)
        _, spikes, _ = event_wave(
            indptr, indices, delays, shift, elen, source, -1, mask, t_first, parent, length, pool, link, tail
        )
        if spikes >= 0:
            return spikes
        nblocks *= 2


# Written out, not shared: event_wave's parameters, passed on to it (compiled kernels take their
# arrays one by one, not as a record).
@njit(cache=True, nogil=True)
def event_plan(
    indptr: IntArray,
    indices: IntArray,
    delays: IntArray | None,
    shift: Int,
    elen: F64Array,
    source: Int,
    goal: Int,
    mask: Int,
    t_first: IntArray,
    parent: IntArray,
    length: F64Array,
    pool: IntArray,
    link: IntArray,
    tail: IntArray,
    out: IntArray,
) -> Int:
    """Wave until ``goal`` fires, then trace its causes into ``out``; returns the path's node count (0: no path).

    -1: the queue was too small (see :func:`event_wave`); enlarge it and call again.
    """
    goal_time, spikes, _ = event_wave(
        indptr, indices, delays, shift, elen, source, goal, mask, t_first, parent, length, pool, link, tail
    )
    if spikes < 0:
        return -1
    if goal_time < 0:
        return 0
    return follow_parents(parent, source, goal, out)
