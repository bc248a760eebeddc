"""Compiled kernels of incremental replanning on the grid engine (per-cell delays).

The state is a full wave's first-spike times ``t`` from one source (cells padded as in
:mod:`spikenav.swp.grid._kernels`; ``dcell[j]`` is the delay of entering cell ``j``, 0 = no
neuron; ``t`` is -1 for a neuron that never fires and for a cell with no neuron). After delays
change, only neurons whose first-spike time changes fire again:

* **rises** (a cell became dearer, or was removed): the neurons that lose every tight input
  (``t[w] + dcell[v] == t[v]`` from an unaffected ``w``) are found in order of their old time
  (Ramalingam and Reps' dynamic shortest-path repair), then a wave restricted to them gives their
  new times, its boundary (the unaffected neighbours) firing at their unchanged times;
* **falls** (a cell became cheaper, or came back): a wave started at the changed neurons that
  fire earlier, spreading while it improves a first-spike time.

Every delay into a neuron is the same, so in each wave the first arrival at a neuron is final
(as in :mod:`spikenav.swp.grid._cells`): each neuron is queued at most once per phase, on an
intrusive list per bucket (``nxt``), with no decrease-key; the boundary's firings and the
changed neurons join the bucket queue in time order from a sorted list. The work is
proportional to the neurons that fire again and their neighbours, plus a sort of their boundary
times (a counting sort over the time range they span). Times equal a fresh wave's exactly (the
tests compare); the causal path to a goal is then read by
:func:`spikenav.swp.grid._cells.goal_causes` from the times alone.

A change is checked and translated to cells, and a cell's delay set, by
:mod:`spikenav.swp.replan._changes`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._queue import list_push, list_take
from spikenav.swp._types import I64Array, Int, IntArray
from spikenav.swp.replan._changes import set_delay

#: ``t`` of a neuron whose time rose and whose new time is not known yet (during a repair).
_LOST = -3
#: ``t`` of a neuron queued for the support check (its old time is the bucket's).
_QUEUED = -4
_NEVER = np.int64(1) << 62


@njit(cache=True)
def _sorted_order(keys: IntArray, n: Int) -> I64Array:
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
def _seed_order(keys: IntArray, ns: Int) -> tuple[I64Array, Int]:
    """Order of the seeds ``keys[:ns]`` (each joins the queue at its time) and the first step."""
    order = _sorted_order(keys, ns)
    return order, keys[order[0]] if ns > 0 else 0


@njit(cache=True, inline="always")
def _step_time(keys: IntArray, order: IntArray, si: Int, pending: Int, cur: Int) -> Int:
    """The step to run: ``cur``, or, with nothing queued, the next seed's time."""
    if pending == 0 and keys[order[si]] > cur:
        seed_time: Int = keys[order[si]]
        return seed_time
    return cur


@njit(cache=True, inline="always")
def _u(i: Int) -> Int:
    """An index as unsigned: no negative-index wraparound code (cells are never negative)."""
    return np.uint64(i)


@njit(cache=True, inline="always")
def _set_time(t: IntArray, head: IntArray, nxt: IntArray, mask: Int, v: Int, tv: Int) -> None:
    """Neuron ``v`` fires at ``tv``: its time, and its place in that step's bucket."""
    t[_u(v)] = tv
    list_push(head, nxt, tv & mask, v)


@njit(cache=True)
def repair(
    dcell: IntArray,
    deg: IntArray,
    off: IntArray,
    t: IntArray,
    source: Int,
    changed: IntArray,
    new_delay: IntArray,
    mask: Int,
    nxt: IntArray,
    lost: IntArray,
    skeys: IntArray,
    sitems: IntArray,
) -> Int:
    """Apply ``dcell[changed[k]] = new_delay[k]`` and repair the first-spike times ``t`` in place.

    ``mask + 1`` buckets, a power of two above every delay (old and new); ``nxt`` (int per cell)
    holds the bucket lists, ``lost`` (int per cell) receives the neurons whose time rose,
    ``skeys``/``sitems`` (int per cell) their boundary times. ``deg``
    (neighbour counts, :func:`~spikenav.swp.grid._cells.cwave`) is kept up to date.
    Returns the number of neurons that fired again.
    """
    nb = mask + 1
    head = np.full(nb, -1, np.int64)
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
            set_delay(dcell, deg, off, v, new)
            if t[v] >= 0 and v != source:
                keys[ns] = t[v]
                items[ns] = v
                t[v] = _QUEUED
                ns += 1
    naff, nlost = _invalidate(dcell, off, t, keys, items, ns, mask, nxt, lost, head)
    nseed = 0
    refired = naff
    best: Int
    # each lost neuron's boundary time: its earliest unaffected neighbour (which fires at its own,
    # unchanged time); then the wave spreads among the lost neurons from there
    for a in range(naff - 1, -1, -1):  # (backwards: the wave below starts where this ends, in cache)
        v = lost[a]
        if t[_u(v)] != _LOST:
            continue
        best = _NEVER
        for d in range(8):  # branch-free: min over the fired (t >= 0) neighbours
            tw = np.int64(t[_u(v + off[d])])
            best = min(best, tw if tw >= 0 else _NEVER)
        if best < _NEVER:
            skeys[nseed] = best
            sitems[nseed] = v
            nseed += 1
    if _refire(dcell, off, t, skeys, sitems, nseed, mask, nxt, head) < nlost:  # some never fire again
        for a in range(naff):
            v = lost[a]
            if t[_u(v)] < -2:
                t[_u(v)] = -1
    # ---------------------------------------------------------------- falls (and returns)
    ns = 0
    for k in range(m):
        v = changed[k]
        old = np.int64(dcell[v])
        new = np.int64(new_delay[k])
        if new > 0 and (old == 0 or new < old):
            set_delay(dcell, deg, off, v, new)
            best = -1
            for d in range(8):
                tw = np.int64(t[_u(v - off[d])])
                if tw >= 0 and (best < 0 or tw < best):
                    best = tw
            if best >= 0 and (t[v] < 0 or best + new < t[v]):
                keys[ns] = best
                items[ns] = v
                ns += 1
    refired += _improve(dcell, off, t, keys, items, ns, mask, nxt, head, lost)
    return refired


# Written out, not shared: the repair state's parameters one by one, as in _improve (compiled
# kernels take arrays, not a record).
@njit(cache=True)
def _invalidate(
    dcell: IntArray,
    off: IntArray,
    t: IntArray,
    keys: IntArray,
    items: IntArray,
    ns: Int,
    mask: Int,
    nxt: IntArray,
    lost: IntArray,
    head: IntArray,
) -> tuple[Int, Int]:
    """Find, in order of their old time, the neurons that lose every tight input (Ramalingam and Reps).

    ``items[:ns]`` (old times ``keys``, ``t`` = ``_QUEUED``) start it. A neuron queued at old time
    ``cur`` is supported if a neighbour fired at ``cur - delay`` (neurons earlier than ``cur`` are
    final); if not, it is lost (listed in ``lost``; ``t`` = ``_LOST``, -1 if removed) and its tight
    successors are queued. Returns the number of lost neurons, and of those not removed.
    """
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])  # scalars: arrays may alias
    order, cur = _seed_order(keys, ns)
    naff = 0
    nlost: Int = 0  # (not removed)
    pending = 0
    si = 0
    # Written out, not shared: the seeded list queue's loop of each repair phase, the phase's work
    # inside it (a shared driver would call that work through a function argument, per neuron).
    while si < ns or pending > 0:  # (the seeded list queue: each repair phase runs one)
        cur = _step_time(keys, order, si, pending, cur)
        while si < ns and keys[order[si]] == cur:  # a changed neuron whose old time is now
            list_push(head, nxt, cur & mask, items[order[si]])
            pending += 1
            si += 1
        v = list_take(head, cur & mask)
        while v >= 0:  # neurons of old time cur that may have lost their tight inputs
            nv = nxt[_u(v)]
            pending -= 1
            dv = np.int64(dcell[_u(v)])
            tw = cur - dv
            support = 0
            if dv > 0 and tw >= 0:
                for d in range(8):  # (no early exit: branch-free is faster here)
                    support += t[_u(v + offs[d])] == tw
            if support > 0:
                t[_u(v)] = cur
            else:
                t[_u(v)] = _LOST if dv > 0 else -1
                nlost += dv > 0
                lost[_u(naff)] = v
                naff += 1
                for d in range(8):  # its tight successors may lose their support too
                    x = v + offs[d]
                    tx = np.int64(t[_u(x)])
                    if tx == cur + np.int64(dcell[_u(x)]):  # (no neuron: t = -1; queued, lost: t < -1)
                        t[_u(x)] = _QUEUED
                        list_push(head, nxt, tx & mask, x)
                        pending += 1
            v = nv
        cur += 1
    return naff, nlost


@njit(cache=True)
def _refire(
    dcell: IntArray,
    off: IntArray,
    t: IntArray,
    skeys: IntArray,
    sitems: IntArray,
    ns: Int,
    mask: Int,
    nxt: IntArray,
    head: IntArray,
) -> Int:
    """New times of the lost neurons (``t < -2``): their boundary neurons fire at their own times
    (``skeys``, joined in time order), then the wave spreads among the lost neurons. Returns the
    number of lost neurons that fired.
    """
    order, cur = _seed_order(skeys, ns)
    pending = 0
    fired = 0
    si = 0
    # Written out, not shared: the seeded list queue's loop of each repair phase, the phase's work
    # inside it (a shared driver would call that work through a function argument, per neuron).
    while si < ns or pending > 0:  # (the seeded list queue: each repair phase runs one)
        cur = _step_time(skeys, order, si, pending, cur)
        while si < ns and skeys[order[si]] == cur:
            v = sitems[order[si]]
            if t[_u(v)] < -2:
                tv = cur + np.int64(dcell[_u(v)])
                _set_time(t, head, nxt, mask, v, tv)
                pending += 1
            si += 1
        v = list_take(head, cur & mask)
        while v >= 0:
            nv = nxt[_u(v)]
            pending -= 1
            fired += 1
            for d in range(8):
                x = v + off[d]
                if t[_u(x)] < -2:
                    tx = cur + np.int64(dcell[_u(x)])
                    _set_time(t, head, nxt, mask, x, tx)
                    pending += 1
            v = nv
        cur += 1
    return fired


# Written out, not shared: the repair state's parameters one by one, as in _invalidate (compiled
# kernels take arrays, not a record).
@njit(cache=True)
def _improve(
    dcell: IntArray,
    off: IntArray,
    t: IntArray,
    keys: IntArray,
    items: IntArray,
    ns: Int,
    mask: Int,
    nxt: IntArray,
    head: IntArray,
    rec: IntArray,
) -> Int:
    """Falls: a wave from the changed neurons ``items`` (their earliest neighbour fired at ``keys``),
    spreading while it improves a first-spike time. Returns the neurons that fired again, listed in
    ``rec`` (as far as it holds them; a repair of falls only leaves there the neurons whose time fell).
    """
    order, cur = _seed_order(keys, ns)
    refired = 0
    pending = 0
    si = 0
    # Written out, not shared: the seeded list queue's loop of each repair phase, the phase's work
    # inside it (a shared driver would call that work through a function argument, per neuron).
    while si < ns or pending > 0:  # (the seeded list queue: each repair phase runs one)
        cur = _step_time(keys, order, si, pending, cur)
        while si < ns and keys[order[si]] == cur:
            v = items[order[si]]
            tv = cur + np.int64(dcell[v])
            if t[v] < 0 or tv < t[v]:
                _set_time(t, head, nxt, mask, v, tv)
                pending += 1
            si += 1
        v = list_take(head, cur & mask)
        while v >= 0:
            nv = nxt[_u(v)]
            pending -= 1
            if refired < rec.shape[0]:
                rec[refired] = v
            refired += 1
            for d in range(8):
                x = v + off[d]
                dx = np.int64(dcell[_u(x)])
                if dx == 0:
                    continue
                tx = cur + dx
                tt = np.int64(t[_u(x)])
                if tt < 0 or tx < tt:
                    _set_time(t, head, nxt, mask, x, tx)
                    pending += 1
            v = nv
        cur += 1
    return refired
