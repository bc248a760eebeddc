"""Compiled kernels of the goal-directed repair (Lifelong Planning A*) on the grid engine (per-cell delays).

The state is every cell's stored first-spike time ``t`` (``g`` in LPA*; -1: none, infinite) and a
queue ``U`` of the *inconsistent* neurons: those whose ``t`` differs from ``rhs``, the time their
inputs give (``min(t of the 8 neighbours that fired) + dcell[v]``; computed on demand, never
stored). A neuron's key is ``min(t, rhs) + h``, with ``h`` a consistent lower bound of its delay to
the goal (``h[u] <= dcell[v] + h[v]`` for every synapse ``u -> v``):

* ``h[u] = tb[u] - hd[u]`` from a wave fired *from the goal* (``tb``) on delays ``hd`` that never
  exceed the current ones (0: no neuron, as an infinite delay), and ``h[goal] = -dcell[goal]``:
  ``h`` is then the delay to the goal *minus the goal's own*, so a key is the time at which a
  neuron's route would reach the goal's input (the tightest consistent value at the goal; the
  goal's key is clipped at 0). -1 in ``tb``: the neuron cannot reach the goal (key :data:`KINF`,
  kept apart on the far list);
* ``hmode = 0``: ``h = 0`` (a plain time-ordered repair, used to complete every neuron).

:func:`~spikenav.swp.replan._goal_run.run` pops neurons in key order (a bucket per key value,
doubly linked lists so that a key can change in place) until the goal is consistent and no queued key is at most the goal's
(``t[goal] + h[goal]``), ties included. Then (LPA*'s invariant, with ``h`` consistent) every
neuron with ``T + h <= K`` holds its exact time ``T``, and no neuron holds a time below its exact
one with ``t + h <= K``: the goal's tight ancestors are exact and none of their neighbours looks
tight falsely, so the causal readout (:func:`~spikenav.swp.grid._cells.goal_causes`) equals a fresh
wave's. (Both follow from the final state alone: a neuron with ``t`` too high on its exact route,
or too low, leads by consistency of ``h`` to a queued neuron of key ``<= K``.) Neurons not popped
keep their inconsistency in the queue, which persists across repairs.

Queue layout: ``Q`` has ``2 S + 2`` list heads: buckets ``0..S-1`` (one per key), ``S`` the
overflow (finite keys ``>= S``), ``S + 1`` the far list, then ``S`` buckets of a second level, by
``k2`` (clipped to ``S - 1``), for the key :func:`run` is popping; ``qkey[v]``/``qk2[v]`` are
``v``'s key (``qkey`` -1: not queued), ``qnxt``/``qprv`` the links; ``st[0]`` a lower bound of the
smallest non-empty first-level bucket.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._types import Int, IntArray
from spikenav.swp.replan._changes import set_delay

#: Key of a neuron that cannot reach the goal, and "infinite" time.
KINF = np.int64(1) << 62
#: :func:`~spikenav.swp.replan._goal_run.run` status: done; the buckets must grow (:func:`regrow`)
#: before it goes on; or it popped its budget of neurons (the state is valid: call again, or
#: replace it by a full wave and :func:`clear`).
DONE, GROW, BUDGET = 0, 1, 2


@njit(cache=True, inline="always")
def bucket_of(k: Int, S: Int) -> Int:
    if k < S:
        return k
    return S + 1 if k >= KINF else S


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here;
# _goal_run.run writes this link out in its loops (inlined helpers there cost 2-3x, see its docstring).
@njit(cache=True, inline="always")
def _link(
    Q: IntArray,
    qnxt: IntArray,
    qprv: IntArray,
    qkey: IntArray,
    qk2: IntArray,
    st: IntArray,
    S: Int,
    v: Int,
    k: Int,
    k2: Int,
) -> None:
    """Queue ``v`` with key ``(k, k2)`` on the first level (outside the popping loop)."""
    k = max(k, 0)  # (only the goal's key can be below 0: a stale time below its new delay; earlier is safe)
    b = bucket_of(k, S)
    if k < st[0]:
        st[0] = k
    h = Q[b]  # (written out, not a helper: see _goal_run.run on inlined helpers)
    qnxt[v] = h
    qprv[v] = -1
    if h >= 0:
        qprv[h] = v
    Q[b] = v
    qkey[v] = k
    qk2[v] = max(k2, 0)


@njit(cache=True, inline="always")
def _unlink(Q: IntArray, qnxt: IntArray, qprv: IntArray, qkey: IntArray, S: Int, v: Int) -> None:
    p = qprv[v]  # (written out, not a helper: see _goal_run.run on inlined helpers)
    n = qnxt[v]
    if p >= 0:
        qnxt[p] = n
    else:
        Q[bucket_of(qkey[v], S)] = n
    if n >= 0:
        qprv[n] = p
    qkey[v] = -1


@njit(cache=True, inline="always")
def _h(tb: IntArray, hd: IntArray, dcell: IntArray, hmode: Int, goal: Int, v: Int) -> Int:
    if hmode == 0:
        return np.int64(0)
    if v == goal:  # (the tightest consistent value: a key is then the time of the goal's input)
        return -np.int64(dcell[v])
    x = np.int64(tb[v])
    if x < 0:
        return KINF
    return x - np.int64(hd[v])


@njit(cache=True, inline="always")
def _rhs(t: IntArray, dcell: IntArray, offs: tuple[Int, ...], v: Int) -> Int:
    dv = np.int64(dcell[v])
    if dv == 0:
        return KINF
    m = KINF
    for d in range(8):
        tw = np.int64(t[v + offs[d]])
        m = min(m, tw if tw >= 0 else KINF)
    return m + dv if m < KINF else KINF


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here
# (compiled kernels take arrays, not a record; Replanner._qargs binds them once).
@njit(cache=True, inline="always")
def _update(
    t: IntArray,
    dcell: IntArray,
    offs: tuple[Int, ...],
    tb: IntArray,
    hd: IntArray,
    hmode: Int,
    goal: Int,
    Q: IntArray,
    qnxt: IntArray,
    qprv: IntArray,
    qkey: IntArray,
    qk2: IntArray,
    st: IntArray,
    S: Int,
    source: Int,
    v: Int,
) -> None:
    """LPA*'s UpdateVertex: queue ``v`` with its key if inconsistent, else take it off the queue."""
    if v == source:
        return
    r = _rhs(t, dcell, offs, v)
    g = np.int64(t[v])
    g = g if g >= 0 else KINF
    if g == r:
        if qkey[v] >= 0:
            _unlink(Q, qnxt, qprv, qkey, S, v)
        return
    h = _h(tb, hd, dcell, hmode, goal, v)
    k2 = min(g, r)
    k = KINF if h >= KINF else k2 + h
    if qkey[v] >= 0:
        if qkey[v] == max(k, 0) and qk2[v] == max(k2, 0):  # (as _link stores them)
            return
        _unlink(Q, qnxt, qprv, qkey, S, v)
    _link(Q, qnxt, qprv, qkey, qk2, st, S, v, k, k2)


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here
# (compiled kernels take arrays, not a record; Replanner._qargs binds them once).
@njit(cache=True, inline="always")
def _lose(
    t: IntArray,
    dcell: IntArray,
    offs: tuple[Int, ...],
    tb: IntArray,
    hd: IntArray,
    hmode: Int,
    goal: Int,
    Q: IntArray,
    qnxt: IntArray,
    qprv: IntArray,
    qkey: IntArray,
    qk2: IntArray,
    st: IntArray,
    S: Int,
    source: Int,
    u: Int,
    g: Int,
) -> None:
    """``t[u]`` (was ``g``) becomes infinite: update the neighbours that may have depended on it."""
    t[u] = -1
    for d in range(8):
        s = u + offs[d]
        ds = np.int64(dcell[s])
        if ds == 0 or s == source:
            continue
        if qkey[s] >= 0 or np.int64(t[s]) == g + ds:
            _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, s)


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here
# (compiled kernels take arrays, not a record; Replanner._qargs binds them once).
@njit(cache=True)
def apply_changes(
    t: IntArray,
    dcell: IntArray,
    deg: IntArray,
    off: IntArray,
    tb: IntArray,
    hd: IntArray,
    hmode: Int,
    goal: Int,
    Q: IntArray,
    qnxt: IntArray,
    qprv: IntArray,
    qkey: IntArray,
    qk2: IntArray,
    st: IntArray,
    source: Int,
    changed: IntArray,
    new_delay: IntArray,
) -> None:
    """Set ``dcell[changed[k]] = new_delay[k]`` and queue what became inconsistent. A removed cell
    (delay 0) loses its time at once (no neuron has a time), so no input is ever read from one.
    """
    S = (Q.shape[0] - 2) // 2
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    for k in range(changed.shape[0]):
        set_delay(dcell, deg, off, changed[k], new_delay[k])
    for k in range(changed.shape[0]):
        v = changed[k]
        if dcell[v] == 0:
            if qkey[v] >= 0:
                _unlink(Q, qnxt, qprv, qkey, S, v)
            g = np.int64(t[v])
            if g >= 0:
                _lose(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, v, g)
        else:
            _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, v)


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here
# (compiled kernels take arrays, not a record; Replanner._qargs binds them once).
@njit(cache=True)
def rekey(
    t: IntArray,
    dcell: IntArray,
    off: IntArray,
    tb: IntArray,
    hd: IntArray,
    hmode: Int,
    goal: Int,
    Q: IntArray,
    qnxt: IntArray,
    qprv: IntArray,
    qkey: IntArray,
    qk2: IntArray,
    st: IntArray,
    source: Int,
    cells: IntArray,
    n: Int,
) -> None:
    """New keys for the queued neurons among ``cells[:n]`` (their ``h`` changed)."""
    S = (Q.shape[0] - 2) // 2
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    for a in range(n):
        v = cells[a]
        if qkey[v] >= 0:
            _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, v)


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here
# (compiled kernels take arrays, not a record; Replanner._qargs binds them once).
@njit(cache=True)
def rekey_all(
    t: IntArray,
    dcell: IntArray,
    off: IntArray,
    tb: IntArray,
    hd: IntArray,
    hmode: Int,
    goal: Int,
    Q: IntArray,
    qnxt: IntArray,
    qprv: IntArray,
    qkey: IntArray,
    qk2: IntArray,
    st: IntArray,
    source: Int,
    buf: IntArray,
) -> Int:
    """Every queued neuron keyed again with heuristic mode ``hmode``; returns the queue's size."""
    S = (Q.shape[0] - 2) // 2
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    n = 0
    for b in range(S + 2):
        v = Q[b]
        while v >= 0:
            buf[n] = v
            n += 1
            v = qnxt[v]
        Q[b] = -1
    for a in range(n):
        qkey[buf[a]] = -1
    st[0] = S
    for a in range(n):
        _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, buf[a])
    return n


@njit(cache=True)
def clear(Q: IntArray, qnxt: IntArray, qkey: IntArray, st: IntArray) -> None:
    """Empty the queue (every neuron's time was set by a full wave)."""
    for b in range(Q.shape[0]):
        v = Q[b]
        while v >= 0:
            qkey[v] = -1
            v = qnxt[v]
        Q[b] = -1
    st[0] = (Q.shape[0] - 2) // 2


@njit(cache=True)
def regrow(
    Q: IntArray, Q2: IntArray, qnxt: IntArray, qprv: IntArray, qkey: IntArray, qk2: IntArray, st: IntArray
) -> None:
    """Move the queue to ``Q2`` (more buckets): the overflow's keys that now fit get theirs."""
    S = (Q.shape[0] - 2) // 2
    S2 = (Q2.shape[0] - 2) // 2
    for b in range(Q2.shape[0]):
        Q2[b] = -1
    for b in range(S):
        Q2[b] = Q[b]
    Q2[S2 + 1] = Q[S + 1]
    v = Q[S]
    while v >= 0:
        nv = qnxt[v]
        _link(Q2, qnxt, qprv, qkey, qk2, st, S2, v, qkey[v], qk2[v])
        v = nv
