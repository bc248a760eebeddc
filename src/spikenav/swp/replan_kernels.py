"""Compiled kernels of incremental replanning on the grid engine (per-cell delays).

The state is a full wave's first-spike times ``t`` from one source (cells padded as in
:mod:`spikenav.swp.grid_kernels`; ``dcell[j]`` is the delay of entering cell ``j``, 0 = no
neuron; ``t`` is -1 for a neuron that never fires and for a cell with no neuron). After delays
change, only neurons whose first-spike time changes fire again:

* **rises** (a cell became dearer, or was removed): the neurons that lose every tight input
  (``t[w] + dcell[v] == t[v]`` from an unaffected ``w``) are found in order of their old time
  (Ramalingam and Reps' dynamic shortest-path repair), then a wave restricted to them gives their
  new times, its boundary (the unaffected neighbours) firing at their unchanged times;
* **falls** (a cell became cheaper, or came back): a wave started at the changed neurons that
  fire earlier, spreading while it improves a first-spike time.

Every delay into a neuron is the same, so in each wave the first arrival at a neuron is final
(as in :mod:`spikenav.swp.cell_kernels`): each neuron is queued at most once per phase, on an
intrusive list per bucket (``nxt``), with no decrease-key; the boundary's firings and the
changed neurons join the bucket queue in time order from a sorted list. The work is
proportional to the neurons that fire again and their neighbours, plus a sort of their boundary
times (a counting sort over the time range they span). Times equal a fresh wave's exactly (the
tests compare); the causal path to a goal is then read by
:func:`spikenav.swp.cell_kernels.goal_causes` from the times alone.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: ``t`` of a neuron whose time rose and whose new time is not known yet (during a repair).
_LOST = -3
#: ``t = _QUEUED - old time``: a neuron queued for the support check (its old time is the bucket's).
_QUEUED = -4
_NEVER = np.int64(1) << 62


@njit(cache=True)
def _sorted_order(keys, n):
    """Indices ``0..n-1`` ordered by ``keys[:n]`` (counting sort when the key range is small)."""
    if n == 0:
        return np.empty(0, np.int64)
    kmin = keys[0]
    kmax = keys[0]
    for a in range(n):
        k = keys[a]
        if k < kmin:
            kmin = k
        if k > kmax:
            kmax = k
    span = kmax - kmin + 1
    if span > 8 * n + 1024:
        return np.argsort(keys[:n], kind="mergesort")
    cnt = np.zeros(span + 1, np.int64)
    for a in range(n):
        cnt[keys[a] - kmin + 1] += 1
    for k in range(span):
        cnt[k + 1] += cnt[k]
    order = np.empty(n, np.int64)
    for a in range(n):
        k = keys[a] - kmin
        order[cnt[k]] = a
        cnt[k] += 1
    return order


@njit(cache=True, inline="always")
def _push(head, nxt, b, v):
    nxt[v] = head[b]
    head[b] = v


@njit(cache=True, inline="always")
def _set_delay(dcell, deg, off, v, new):
    """``dcell[v] = new``, keeping the neighbour counts when a neuron appears or disappears."""
    if (dcell[v] > 0) != (new > 0):
        step = 1 if new > 0 else -1
        for d in range(8):
            deg[v + off[d]] += step
    dcell[v] = new


@njit(cache=True)
def repair(dcell, deg, off, t, source, changed, new_delay, mask, nxt, lost):
    """Apply ``dcell[changed[k]] = new_delay[k]`` and repair the first-spike times ``t`` in place.

    ``mask + 1`` buckets, a power of two above every delay (old and new); ``nxt`` (int per cell)
    holds the bucket lists (a neuron queued for the support check keeps its old time encoded in
    ``t`` as ``_QUEUED - time``), ``lost`` (int per cell) receives the neurons whose time rose. ``deg`` (neighbour
    counts, :func:`~spikenav.swp.cell_kernels.cwave`) is kept up to date.
    Returns the number of neurons that fired again.
    """
    nb = mask + 1
    head = np.full(nb, -1, np.int64)
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])  # scalars: arrays may alias
    # ---------------------------------------------------------------- rises (and removals)
    m = changed.shape[0]
    keys = np.empty(m, np.int64)
    items = np.empty(m, np.int64)
    ns = 0
    for k in range(m):
        v = changed[k]
        old = np.int64(dcell[v])
        new = np.int64(new_delay[k])
        if new == 0 or (old > 0 and new > old):
            _set_delay(dcell, deg, off, v, new)
            if t[v] >= 0 and v != source:
                keys[ns] = t[v]
                items[ns] = v
                t[v] = _QUEUED - t[v]
                ns += 1
    order = _sorted_order(keys, ns)
    naff = 0
    pending = 0
    si = 0
    cur = keys[order[0]] if ns > 0 else 0
    while si < ns or pending > 0:
        if pending == 0 and keys[order[si]] > cur:
            cur = keys[order[si]]
        while si < ns and keys[order[si]] == cur:  # a changed neuron whose old time is now
            v = items[order[si]]
            _push(head, nxt, cur & mask, v)
            pending += 1
            si += 1
        b = cur & mask
        v = head[b]
        head[b] = -1
        while v >= 0:  # neurons of old time cur that may have lost their tight inputs
            nv = nxt[v]
            pending -= 1
            dv = np.int64(dcell[v])
            tw = cur - dv
            support = 0
            if dv > 0 and tw >= 0:
                for d in range(8):  # (no early exit: branch-free is faster here)
                    support += t[v + offs[d]] == tw
            if support > 0:
                t[v] = cur
            else:
                t[v] = _LOST if dv > 0 else -1
                lost[naff] = v
                naff += 1
                for d in range(8):  # its tight successors may lose their support too
                    x = v + offs[d]
                    tx = t[x]
                    if tx == cur + np.int64(dcell[x]):  # (no neuron: t = -1; queued, lost: t < -1)
                        t[x] = _QUEUED - tx
                        _push(head, nxt, tx & mask, x)
                        pending += 1
            v = nv
        cur += 1
    # new times of the lost neurons: their unaffected neighbours fire at their own times (in
    # time order, from a sorted list), then the wave spreads among the lost neurons
    keys = np.empty(naff, np.int64)
    items = np.empty(naff, np.int64)
    ns = 0
    for a in range(naff):
        v = lost[a]
        if t[v] != _LOST:
            continue
        best = _NEVER
        for d in range(8):  # branch-free: min over the fired (t >= 0) neighbours
            tw = np.int64(t[v + offs[d]])
            best = min(best, tw if tw >= 0 else _NEVER)
        if best < _NEVER:
            keys[ns] = best
            items[ns] = v
            ns += 1
    order = _sorted_order(keys, ns)
    pending = 0
    si = 0
    cur = keys[order[0]] if ns > 0 else 0
    while si < ns or pending > 0:
        if pending == 0 and keys[order[si]] > cur:
            cur = keys[order[si]]
        while si < ns and keys[order[si]] == cur:
            v = items[order[si]]
            if t[v] == _LOST:
                tv = cur + np.int64(dcell[v])
                t[v] = tv
                _push(head, nxt, tv & mask, v)
                pending += 1
            si += 1
        b = cur & mask
        v = head[b]
        head[b] = -1
        while v >= 0:
            nv = nxt[v]
            pending -= 1
            for d in range(8):
                x = v + offs[d]
                if t[x] == _LOST:
                    tx = cur + np.int64(dcell[x])
                    t[x] = tx
                    _push(head, nxt, tx & mask, x)
                    pending += 1
            v = nv
        cur += 1
    for a in range(naff):
        v = lost[a]
        if t[v] == _LOST:
            t[v] = -1
    refired = naff
    # ---------------------------------------------------------------- falls (and returns)
    keys = np.empty(m, np.int64)
    items = np.empty(m, np.int64)
    ns = 0
    for k in range(m):
        v = changed[k]
        old = np.int64(dcell[v])
        new = np.int64(new_delay[k])
        if new > 0 and (old == 0 or new < old):
            _set_delay(dcell, deg, off, v, new)
            best = -1
            for d in range(8):
                tw = np.int64(t[v - offs[d]])
                if tw >= 0 and (best < 0 or tw < best):
                    best = tw
            if best >= 0 and (t[v] < 0 or best + new < t[v]):
                keys[ns] = best
                items[ns] = v
                ns += 1
    order = _sorted_order(keys, ns)
    pending = 0
    si = 0
    cur = keys[order[0]] if ns > 0 else 0
    while si < ns or pending > 0:
        if pending == 0 and keys[order[si]] > cur:
            cur = keys[order[si]]
        while si < ns and keys[order[si]] == cur:
            v = items[order[si]]
            tv = cur + np.int64(dcell[v])
            if t[v] < 0 or tv < t[v]:
                t[v] = tv
                _push(head, nxt, tv & mask, v)
                pending += 1
            si += 1
        b = cur & mask
        v = head[b]
        head[b] = -1
        while v >= 0:
            nv = nxt[v]
            pending -= 1
            refired += 1
            for d in range(8):
                x = v + offs[d]
                dx = np.int64(dcell[x])
                if dx == 0:
                    continue
                tx = cur + dx
                if t[x] < 0 or tx < t[x]:
                    t[x] = tx
                    _push(head, nxt, tx & mask, x)
                    pending += 1
            v = nv
        cur += 1
    return refired
