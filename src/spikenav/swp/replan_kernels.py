"""Compiled kernels of incremental replanning on the grid engine (per-cell delays).

The state is a full wave's first-spike times ``t`` from one source (cells padded as in
:mod:`spikenav.swp.grid_kernels`; ``dcell[j]`` is the delay of entering cell ``j``, 0 = no
neuron). After delays change, only neurons whose first-spike time changes fire again:

* **rises** (a cell became dearer, or was removed): the neurons that lose every tight input
  (``t[w] + D == t[v]`` from an unaffected ``w``) are found in order of their old time, then
  their new times are computed by a wave restricted to them, seeded from their unaffected
  inputs (Ramalingam and Reps' dynamic shortest-path repair, on bucket queues: integer delays);
* **falls** (a cell became cheaper, or came back): a wave started only at the changed neurons
  that fire earlier, spreading while it improves a first-spike time.

Times equal a fresh wave's exactly (the tests compare). The path to a goal is then read by
:func:`tree_path`: causes recomputed over the goal's tight ancestors only, with the wave's rule
(shortest route in metres, then the lowest id).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .bucket_queue import LENGTH_TOL_M


@njit(cache=True, inline="always")
def _link(head, nxt, prv, inq, b, v):
    """Put neuron ``v`` on bucket ``b`` (doubly linked per-cell lists: one bucket per neuron)."""
    h = head[b]
    nxt[v] = h
    prv[v] = -1
    if h >= 0:
        prv[h] = v
    head[b] = v
    inq[v] = 1


@njit(cache=True, inline="always")
def _unlink(head, nxt, prv, inq, b, v):
    p = prv[v]
    q = nxt[v]
    if p >= 0:
        nxt[p] = q
    else:
        head[b] = q
    if q >= 0:
        prv[q] = p
    inq[v] = 0


@njit(cache=True, inline="always")
def _queue(head, nxt, prv, inq, t, mask, v, tv):
    """Give ``v`` the (better) time ``tv`` and (re)queue it in that time's bucket."""
    if inq[v]:
        _unlink(head, nxt, prv, inq, t[v] & mask, v)
    t[v] = tv
    _link(head, nxt, prv, inq, tv & mask, v)


@njit(cache=True)
def _sorted_by(keys, items):
    order = np.argsort(keys, kind="mergesort")
    return keys[order].copy(), items[order].copy()


@njit(cache=True)
def repair(dcell, off, t, source, changed, new_delay, mark, stamp, mask, nxt, prv, inq, big):
    """Apply ``dcell[changed[k]] = new_delay[k]`` and repair the first-spike times ``t`` in place.

    ``mark`` (int32 per cell, all < ``stamp`` on entry) flags neurons with ``stamp`` (affected
    by a rise), ``stamp + 1`` (checked, still supported) and ``stamp + 2`` (fired earlier after
    a fall). ``mask + 1`` buckets, a power of two above every delay; ``nxt``, ``prv`` (int32) and
    ``inq`` (uint8, all 0) per cell hold the bucket lists; ``big`` is above every time ``t``
    can hold. Each phase is a bucket queue over time whose seeds (changed neurons, at
    arbitrary times) join it once their time is within one maximal delay of the queue's clock.
    Returns the number of neurons that fired again.
    """
    nb = mask + 1
    maxd = mask  # delays are < nb
    head = np.full(nb, -1, np.int64)
    refired = 0
    # ---------------------------------------------------------------- rises (and removals)
    skeys = np.empty(changed.shape[0], np.int64)
    sitems = np.empty(changed.shape[0], np.int64)
    ns = 0
    for k in range(changed.shape[0]):
        v = changed[k]
        old = np.int64(dcell[v])
        new = np.int64(new_delay[k])
        if new == 0 or (old > 0 and new > old):
            dcell[v] = new
            if t[v] >= 0 and v != source:
                skeys[ns] = t[v]
                sitems[ns] = v
                ns += 1
    skeys, sitems = _sorted_by(skeys[:ns], sitems[:ns])
    aff = np.empty(256, np.int64)
    naff = 0
    pending = 0
    si = 0
    cur = skeys[0] if ns > 0 else 0
    while si < ns or pending > 0:
        if pending == 0 and skeys[si] > cur:
            cur = skeys[si]
        while si < ns and skeys[si] <= cur + maxd:
            v = sitems[si]
            if not inq[v]:
                _link(head, nxt, prv, inq, skeys[si] & mask, v)
                pending += 1
            si += 1
        b = cur & mask
        v = head[b]
        head[b] = -1
        while v >= 0:
            nv = nxt[v]
            inq[v] = 0
            pending -= 1
            dv = np.int64(dcell[v])
            supported = False
            if dv > 0:
                for d in range(8):
                    w = v - off[d]
                    if dcell[w] > 0 and mark[w] != stamp and t[w] >= 0 and t[w] + dv == cur:
                        supported = True
                        break
            if supported:
                mark[v] = stamp + 1
            else:
                mark[v] = stamp
                if naff >= aff.shape[0]:
                    a2 = np.empty(2 * aff.shape[0], np.int64)
                    a2[:naff] = aff[:naff]
                    aff = a2
                aff[naff] = v
                naff += 1
                for d in range(8):
                    x = v + off[d]
                    dx = np.int64(dcell[x])
                    if dx > 0 and mark[x] < stamp and not inq[x] and t[x] == cur + dx:
                        _link(head, nxt, prv, inq, (cur + dx) & mask, x)
                        pending += 1
            v = nv
        cur += 1
    # new times of the affected neurons: seeded from unaffected inputs, spread among themselves
    for a in range(naff):
        t[aff[a]] = big
    skeys = np.empty(naff, np.int64)
    sitems = np.empty(naff, np.int64)
    ns = 0
    for a in range(naff):
        v = aff[a]
        dv = np.int64(dcell[v])
        if dv == 0:
            continue
        best = big
        for d in range(8):
            w = v - off[d]
            tw = np.int64(t[w])
            if dcell[w] > 0 and 0 <= tw < big and tw + dv < best:
                best = tw + dv
        if best < big:
            skeys[ns] = best
            sitems[ns] = v
            ns += 1
    skeys, sitems = _sorted_by(skeys[:ns], sitems[:ns])
    pending = 0
    si = 0
    cur = skeys[0] if ns > 0 else 0
    while si < ns or pending > 0:
        if pending == 0 and skeys[si] > cur:
            cur = skeys[si]
        while si < ns and skeys[si] <= cur + maxd:
            v = sitems[si]
            if skeys[si] < t[v]:
                if not inq[v]:
                    pending += 1
                _queue(head, nxt, prv, inq, t, mask, v, skeys[si])
            si += 1
        b = cur & mask
        v = head[b]
        head[b] = -1
        while v >= 0:
            nv = nxt[v]
            inq[v] = 0
            pending -= 1
            for d in range(8):
                x = v + off[d]
                if mark[x] != stamp:
                    continue
                dx = np.int64(dcell[x])
                if dx > 0 and cur + dx < t[x]:
                    if not inq[x]:
                        pending += 1
                    _queue(head, nxt, prv, inq, t, mask, x, cur + dx)
            v = nv
        cur += 1
    for a in range(naff):
        v = aff[a]
        if t[v] == big:
            t[v] = -1
    refired += naff
    # ---------------------------------------------------------------- falls (and returns)
    skeys = np.empty(changed.shape[0], np.int64)
    sitems = np.empty(changed.shape[0], np.int64)
    ns = 0
    for k in range(changed.shape[0]):
        v = changed[k]
        old = np.int64(dcell[v])
        new = np.int64(new_delay[k])
        if new > 0 and (old == 0 or new < old):
            dcell[v] = new
            best = -1
            for d in range(8):
                w = v - off[d]
                if dcell[w] > 0 and t[w] >= 0 and (best < 0 or t[w] + new < best):
                    best = t[w] + new
            if best >= 0 and (t[v] < 0 or best < t[v]):
                skeys[ns] = best
                sitems[ns] = v
                ns += 1
    skeys, sitems = _sorted_by(skeys[:ns], sitems[:ns])
    pending = 0
    si = 0
    cur = skeys[0] if ns > 0 else 0
    while si < ns or pending > 0:
        if pending == 0 and skeys[si] > cur:
            cur = skeys[si]
        while si < ns and skeys[si] <= cur + maxd:
            v = sitems[si]
            if t[v] < 0 or skeys[si] < t[v]:
                if not inq[v]:
                    pending += 1
                _queue(head, nxt, prv, inq, t, mask, v, skeys[si])
            si += 1
        b = cur & mask
        v = head[b]
        head[b] = -1
        while v >= 0:
            nv = nxt[v]
            inq[v] = 0
            pending -= 1
            if mark[v] != stamp + 2:
                mark[v] = stamp + 2
                refired += 1
            for d in range(8):
                x = v + off[d]
                dx = np.int64(dcell[x])
                if dx == 0:
                    continue
                tx = cur + dx
                if t[x] < 0 or tx < t[x]:
                    if not inq[x]:
                        pending += 1
                    _queue(head, nxt, prv, inq, t, mask, x, tx)
            v = nv
        cur += 1
    return refired


@njit(cache=True)
def tree_path(dcell, off, dlen, t, source, goal, seen, stamp, out):
    """The causal path ``source -> goal`` from first-spike times ``t`` alone (into ``out``, start first).

    Causes are recomputed over the goal's tight ancestors, in time order, with the wave's rule:
    the shortest route in metres (``dlen`` per direction; empty: all equal), then the lowest id.
    ``seen`` (int32 per cell, < ``stamp``) marks the ancestors. Returns the node count (0: none).
    """
    if t[goal] < 0:
        return 0
    anc = np.empty(64, np.int64)
    anc[0] = goal
    na = 1
    seen[goal] = stamp
    q = 0
    while q < na:
        v = anc[q]
        q += 1
        dv = np.int64(dcell[v])
        if v == source:
            continue
        for d in range(8):
            w = v - off[d]
            if dcell[w] > 0 and seen[w] != stamp and t[w] >= 0 and t[w] + dv == t[v]:
                seen[w] = stamp
                if na >= anc.shape[0]:
                    a2 = np.empty(2 * anc.shape[0], np.int64)
                    a2[:na] = anc[:na]
                    anc = a2
                anc[na] = w
                na += 1
    keys = np.empty(na, np.int64)
    for a in range(na):
        keys[a] = t[anc[a]] * (np.int64(1) << 32) + a
    order = np.argsort(keys)
    has_len = dlen.shape[0] > 0
    par = np.full(na, -1, np.int64)  # cause as a cell index
    length = np.zeros(na, np.float64)
    pos = np.empty(na, np.int64)
    for a in range(na):
        pos[order[a]] = a
    lookup_cells = np.empty(na, np.int64)
    for a in range(na):
        lookup_cells[a] = anc[order[a]]
    for a in range(na):
        v = lookup_cells[a]
        if v == source:
            continue
        dv = np.int64(dcell[v])
        best_len = 0.0
        best = -1
        for d in range(8):
            w = v - off[d]
            if dcell[w] > 0 and seen[w] == stamp and t[w] >= 0 and t[w] + dv == t[v]:
                # index of w among the sorted ancestors (binary search on time, then scan)
                lo = 0
                hi = a
                while lo < hi:
                    mid = (lo + hi) >> 1
                    if t[lookup_cells[mid]] < t[w]:
                        lo = mid + 1
                    else:
                        hi = mid
                while lookup_cells[lo] != w:
                    lo += 1
                lw = (length[lo] + dlen[d]) if has_len else 0.0
                if best < 0:
                    best, best_len = w, lw
                else:
                    dl = lw - best_len
                    if dl < -LENGTH_TOL_M or (dl <= LENGTH_TOL_M and w < best):
                        best, best_len = w, lw
        par[a] = best
        length[a] = best_len
    # trace back from the goal
    k = 0
    v = goal
    while True:
        out[k] = v
        k += 1
        if v == source:
            break
        lo = 0
        hi = na
        while lo < hi:
            mid = (lo + hi) >> 1
            if t[lookup_cells[mid]] < t[v]:
                lo = mid + 1
            else:
                hi = mid
        while lookup_cells[lo] != v:
            lo += 1
        v = par[lo]
        if v < 0:
            return 0
    for a in range(k // 2):
        tmp = out[a]
        out[a] = out[k - 1 - a]
        out[k - 1 - a] = tmp
    return k
