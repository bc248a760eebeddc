"""Compiled kernel of the goal-directed spike wave: A* as a first-spike wave on a padded grid.

The wave runs on reduced delays ``D'(u, v) = D(u, v) - h(u) + h(v)`` where ``h`` is an
admissible, consistent heuristic to the goal in delay units. Every ``D' >= 0`` (consistency), so
the reduced network is an ordinary SWP whose first-spike times are ``T'(v) = T(v) + h(v) - h(s)``:
neurons fire in the order of ``T(v) + h(v)`` (A*'s ``f``), the goal fires at ``T(g) - h(s)``, and
its causal path is a shortest path on the original delays (exact, like A* with a consistent
heuristic).

``h`` is the octile distance on the padded grid with the least straight delay ``s`` and the least
diagonal delay ``dg`` of the map (``min(dg, 2 s)``): a shortest-path distance on a grid whose every
move costs at most what the map's moves cost, hence consistent. On metric costs (maps imported
from Nav2) that is the octile distance times the least cell cost.

Delays are per target cell and step kind, packed with the neuron's tentative time in one 64-bit
word per cell (one load tests a neighbour). Waiting neurons are entries ``(cell, next)`` on per-
window lists; a neuron whose time improves into an earlier window is queued again there (the
stale entry is skipped when its window comes: the neuron has fired). Entries are never reused
within a wave, so the entry list is also the list of cells to reset afterwards: a query costs
what it touches, not the map's size.

A window is at most the least reduced delay wide, so no spike of a window reaches a neuron of
the same window before that neuron's own time: its neurons' times are final and they may fire in
any order. A neuron has at most one entry per window, so an entry is stale exactly when its
neuron's window is no longer the entry's (no fired flag).

Synaptic events: every delivery made is counted; a neuron that fires stores the latest arrival
of its spikes in its entry's ``next`` field (as ``-2 - time``; the list is done with it), and
afterwards the neurons whose latest arrival is after the goal's time have their late deliveries
taken off: only the wave's front is looked at again, with no per-delivery histogram.
"""

from __future__ import annotations

from numba import njit

from spikenav.swp._queue import list_clear, list_push, list_take, prefetch
from spikenav.swp._types import Int, IntArray

NO_DIR = 127  # the source's cause (none)
#: Tentative time (the high word of a cell's state) of a neuron no spike is on its way to.
UNREACHED = 0x7FFFFFFF
_LOW = 0xFFFFFFFF

_DR = (-1, -1, -1, 0, 0, 1, 1, 1)
_DC = (-1, 0, 1, -1, 1, -1, 0, 1)


@njit(cache=True, inline="always")
def _octile(r: Int, c: Int, gr: Int, gc: Int, s: Int, dg: Int) -> Int:
    dr = abs(r - gr)
    dc = abs(c - gc)
    if dr < dc:
        return s * (dc - dr) + dg * dr
    return s * (dr - dc) + dg * dc


@njit(cache=True, inline="always")
def _arrival(t: Int, dd: Int, ri: Int, ci: Int, d: Int, gr: Int, gc: Int, s: Int, dg: Int, hi: Int, use_h: bool) -> Int:
    """Reduced arrival time of a spike fired at ``t`` by the neuron at ``(ri, ci)`` (heuristic ``hi``)
    along direction ``d`` with delay ``dd``.
    """
    if use_h:
        return t + dd + _octile(ri + _DR[d], ci + _DC[d], gr, gc, s, dg) - hi
    return t + dd


@njit(cache=True, inline="always")
def _late_deliveries(
    state: IntArray, i: Int, t: Int, goal_time: Int, wp: Int, gr: Int, gc: Int, s: Int, dg: Int, use_h: bool
) -> Int:
    """How many of the spikes neuron ``i`` fired at reduced time ``t`` arrive after ``goal_time``."""
    offs = (-wp - 1, -wp, -wp + 1, -1, 1, wp - 1, wp, wp + 1)
    kind = (16, 0, 16, 0, 0, 16, 0, 16)
    ri = i // wp
    ci = i - ri * wp
    hi = _octile(ri, ci, gr, gc, s, dg) if use_h else 0
    n: Int = 0
    for d in range(8):
        dd = (state[i + offs[d]] >> kind[d]) & 0xFFFF
        if dd != 0:
            n += _arrival(t, dd, ri, ci, d, gr, gc, s, dg, hi, use_h) > goal_time
    return n


@njit(cache=True, inline="always")
def _fire(
    state: IntArray,
    pdir: IntArray,
    ent_cell: IntArray,
    ent_next: IntArray,
    head: IntArray,
    used: Int,
    i: Int,
    t: Int,
    wp: Int,
    gr: Int,
    gc: Int,
    s: Int,
    dg: Int,
    shift: Int,
    mask: Int,
    use_h: bool,
) -> tuple[Int, Int, Int]:
    """Neuron ``i`` fires at reduced time ``t``: each neighbour whose time improves takes ``i`` as
    its cause and, unless it waits in that window already, a new entry (from ``used`` on).
    Returns ``(latest arrival, entries added, deliveries)``.
    """
    offs = (-wp - 1, -wp, -wp + 1, -1, 1, wp - 1, wp, wp + 1)
    kind = (16, 0, 16, 0, 0, 16, 0, 16)  # the diagonal delay is the upper half of the low word
    ri: Int
    ci: Int
    hi: Int
    ri = ci = hi = 0
    if use_h:
        ri = i // wp
        ci = i - ri * wp
        hi = _octile(ri, ci, gr, gc, s, dg)
    latest = t
    added = 0
    delivered = 0
    for d in range(8):
        j = i + offs[d]
        sj = state[j]
        dd = (sj >> kind[d]) & 0xFFFF
        if dd == 0:
            continue
        tj = _arrival(t, dd, ri, ci, d, gr, gc, s, dg, hi, use_h)
        delivered += 1
        latest = max(latest, tj)
        tt = sj >> 32
        if tj >= tt:
            continue
        state[j] = (tj << 32) | (sj & _LOW)
        pdir[j] = d
        if tt != UNREACHED and (tt >> shift) == (tj >> shift):
            continue  # queued in this window already: it fires at its new time there
        bj = (tj >> shift) & mask
        n = used + added
        ent_cell[n] = j
        list_push(head, ent_next, bj, n)
        added += 1
    return latest, added, delivered


@njit(cache=True, nogil=True)
def goal_wave(
    state: IntArray,
    wp: Int,
    source: Int,
    goal: Int,
    s: Int,
    dg: Int,
    shift: Int,
    mask: Int,
    pdir: IntArray,
    ent_cell: IntArray,
    ent_next: IntArray,
    head: IntArray,
) -> tuple[Int, Int, Int, Int]:
    """Goal-directed wave from padded cell ``source`` until ``goal`` fires; causes in ``pdir``.

    ``state[j]``: the neuron's reduced tentative time in the high 32 bits (:data:`UNREACHED`:
    none), its straight and diagonal delays in the low 16 + 16 (0: no neuron). Waiting neurons
    are kept per window of ``2**shift`` steps (window ``k`` in list ``head[k & mask]``), at most
    the least reduced delay, so that a window's neurons may fire in any order (see the module
    notes). ``s = dg = 0``: no heuristic. Every time is :data:`UNREACHED` on entry and on return.

    Returns ``(goal_time, spikes, events, entries)``: the goal's time on the original delays
    (-1: not reached), the neurons fired at reduced times up to the goal's, the synaptic
    deliveries arriving by then, and the entries used (-1: the entry arrays were too small;
    -2: a time passed 31 bits).
    """
    cap = ent_cell.shape[0]
    list_clear(head)
    use_h = bool(s > 0 or dg > 0)
    gr = goal // wp
    gc = goal - gr * wp
    sr = source // wp
    h_source = _octile(sr, source - sr * wp, gr, gc, s, dg)
    state[source] = state[source] & _LOW
    pdir[source] = NO_DIR
    ent_cell[0] = source
    list_push(head, ent_next, 0, 0)
    used = 1
    pending = 1
    k = 0
    spikes = 0
    made = 0
    goal_time = -1
    status = 0
    while pending > 0 and status == 0:
        b = k & mask
        e: Int = -1
        while True:
            if e < 0:  # the window's list, then what was queued into it meanwhile (reduced delay 0)
                e = list_take(head, b)
                if e < 0:
                    break
            ne = ent_next[e]
            if ne >= 0:  # the next entry is at a random place: fetch it while this one fires
                prefetch(ent_cell, ne)
            pending -= 1
            i = ent_cell[e]
            fired = e
            e = ne
            t = state[i] >> 32
            if (t >> shift) != k:
                continue  # stale: the neuron fired already (its time improved into an earlier window)
            if goal_time >= 0:
                spikes += t <= goal_time
                continue
            spikes += 1
            if i == goal:
                goal_time = t
                continue
            if used + 8 > cap:
                status = -1
                break
            latest, queued, delivered = _fire(
                state, pdir, ent_cell, ent_next, head, used, i, t, wp, gr, gc, s, dg, shift, mask, use_h
            )
            used += queued
            pending += queued
            made += delivered
            if latest >= UNREACHED:
                status = -2
                break
            ent_next[fired] = -2 - latest  # read back after the wave (the entry's list is done with it)
        if goal_time >= 0:
            break
        k += 1
    late = _reset(state, ent_cell, ent_next, used, goal_time if status == 0 else -1, wp, gr, gc, s, dg, use_h)
    if status < 0:
        return -1, 0, 0, status
    return (goal_time + h_source if goal_time >= 0 else -1), spikes, made - late, used


@njit(cache=True, inline="always")
def _reset(
    state: IntArray,
    ent_cell: IntArray,
    ent_next: IntArray,
    used: Int,
    goal_time: Int,
    wp: Int,
    gr: Int,
    gc: Int,
    s: Int,
    dg: Int,
    use_h: bool,
) -> Int:
    """Make every touched neuron unreached again; returns the deliveries arriving after
    ``goal_time`` (>= 0) of the neurons whose entries say their spikes arrive that late.
    """
    late = 0
    for e in range(used - 1, -1, -1):  # a neuron's fired entry is its last: read before its reset
        c = ent_cell[e]
        sc = state[c]
        if goal_time >= 0 and ent_next[e] < -2 - goal_time:
            late += _late_deliveries(state, c, sc >> 32, goal_time, wp, gr, gc, s, dg, use_h)
        state[c] = (UNREACHED << 32) | (sc & _LOW)
    return late


@njit(cache=True, nogil=True)
def scan_edges(
    indptr: IntArray, indices: IntArray, cells: IntArray, delays: IntArray, wp: Int, dstr: IntArray, ddia: IntArray
) -> bool:
    """One pass over a CSR graph whose nodes sit at padded ``cells`` (ascending): the delay of
    entering each cell straight (``dstr``) and diagonally (``ddia``), zeros on entry.

    Returns false unless every edge joins two 8-neighbouring cells, at most once, every pair of
    8-neighbouring nodes is joined, and the in-edges of one kind into a cell share one delay.
    """
    offs = (-wp - 1, -wp, -wp + 1, -1, 1, wp - 1, wp, wp + 1)
    n = cells.shape[0]
    for u in range(n):
        cu = cells[u]
        seen = 0
        for e in range(indptr[u], indptr[u + 1]):
            dc = cells[indices[e]] - cu
            k = -1
            for kk in range(8):
                if dc == offs[kk]:
                    k = kk
            if k < 0 or (seen >> k) & 1:
                return False
            seen |= 1 << k
            tab = ddia if _DR[k] != 0 and _DC[k] != 0 else dstr
            v = tab[cu + dc]
            if v == 0:
                tab[cu + dc] = delays[e]
            elif v != delays[e]:
                return False
    for u in range(n):  # every neighbouring pair joined: out-degree = number of neighbouring nodes
        cu = cells[u]
        deg = 0
        for kk in range(8):
            c = cu + offs[kk]
            if dstr[c] > 0 or ddia[c] > 0:
                deg += 1
        if deg != indptr[u + 1] - indptr[u]:
            return False
    return True
