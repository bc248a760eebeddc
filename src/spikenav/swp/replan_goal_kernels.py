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

:func:`run` pops neurons in key order (a bucket per key value, doubly linked lists so that a key
can change in place) until the goal is consistent and no queued key is at most the goal's
(``t[goal] + h[goal]``), ties included. Then (LPA*'s invariant, with ``h`` consistent) every
neuron with ``T + h <= K`` holds its exact time ``T``, and no neuron holds a time below its exact
one with ``t + h <= K``: the goal's tight ancestors are exact and none of their neighbours looks
tight falsely, so the causal readout (:func:`~spikenav.swp.cell_kernels.goal_causes`) equals a fresh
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

from .replan_kernels import _set_delay

#: Key of a neuron that cannot reach the goal, and "infinite" time.
KINF = np.int64(1) << 62
#: :func:`run` status: done; the buckets must grow (:func:`regrow`) before it goes on; or it popped
#: its budget of neurons (the state is valid: call again, or replace it by a full wave and :func:`clear`).
DONE, GROW, BUDGET = 0, 1, 2


@njit(cache=True, inline="always")
def _bucket(k, S):
    if k < S:
        return k
    return S + 1 if k >= KINF else S


@njit(cache=True, inline="always")
def _link(Q, qnxt, qprv, qkey, qk2, st, S, v, k, k2):
    """Queue ``v`` with key ``(k, k2)`` on the first level (outside :func:`run`)."""
    k = max(k, 0)  # (only the goal's key can be below 0: a stale time below its new delay; earlier is safe)
    b = _bucket(k, S)
    if k < st[0]:
        st[0] = k
    h = Q[b]
    qnxt[v] = h
    qprv[v] = -1
    if h >= 0:
        qprv[h] = v
    Q[b] = v
    qkey[v] = k
    qk2[v] = max(k2, 0)


@njit(cache=True, inline="always")
def _unlink(Q, qnxt, qprv, qkey, S, v):
    p = qprv[v]
    n = qnxt[v]
    if p >= 0:
        qnxt[p] = n
    else:
        Q[_bucket(qkey[v], S)] = n
    if n >= 0:
        qprv[n] = p
    qkey[v] = -1


@njit(cache=True, inline="always")
def _h(tb, hd, dcell, hmode, goal, v):
    if hmode == 0:
        return np.int64(0)
    if v == goal:  # (the tightest consistent value: a key is then the time of the goal's input)
        return -np.int64(dcell[v])
    x = np.int64(tb[v])
    if x < 0:
        return KINF
    return x - np.int64(hd[v])


@njit(cache=True, inline="always")
def _rhs(t, dcell, offs, v):
    dv = np.int64(dcell[v])
    if dv == 0:
        return KINF
    m = KINF
    for d in range(8):
        tw = np.int64(t[v + offs[d]])
        m = min(m, tw if tw >= 0 else KINF)
    return m + dv if m < KINF else KINF


@njit(cache=True, inline="always")
def _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, v):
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


@njit(cache=True, inline="always")
def _lose(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, u, g):
    """``t[u]`` (was ``g``) becomes infinite: update the neighbours that may have depended on it."""
    t[u] = -1
    for d in range(8):
        s = u + offs[d]
        ds = np.int64(dcell[s])
        if ds == 0 or s == source:
            continue
        if qkey[s] >= 0 or np.int64(t[s]) == g + ds:
            _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, s)


@njit(cache=True)
def apply_changes(t, dcell, deg, off, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, source, changed, new_delay):
    """Set ``dcell[changed[k]] = new_delay[k]`` and queue what became inconsistent. A removed cell
    (delay 0) loses its time at once (no neuron has a time), so no input is ever read from one."""
    S = (Q.shape[0] - 2) // 2
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    for k in range(changed.shape[0]):
        _set_delay(dcell, deg, off, changed[k], new_delay[k])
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


@njit(cache=True)
def rekey(t, dcell, off, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, source, cells, n):
    """New keys for the queued neurons among ``cells[:n]`` (their ``h`` changed)."""
    S = (Q.shape[0] - 2) // 2
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    for a in range(n):
        v = cells[a]
        if qkey[v] >= 0:
            _update(t, dcell, offs, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, S, source, v)


@njit(cache=True)
def rekey_all(t, dcell, off, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, source, buf):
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
def clear(Q, qnxt, qkey, st):
    """Empty the queue (every neuron's time was set by a full wave)."""
    for b in range(Q.shape[0]):
        v = Q[b]
        while v >= 0:
            qkey[v] = -1
            v = qnxt[v]
        Q[b] = -1
    st[0] = (Q.shape[0] - 2) // 2


@njit(cache=True)
def regrow(Q, Q2, qnxt, qprv, qkey, qk2, st):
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


@njit(cache=True)
def run(t, dcell, off, tb, hd, hmode, goal, Q, qnxt, qprv, qkey, qk2, st, source, counts, budget):
    """LPA*'s ComputeShortestPath until cell ``goal`` is settled (``goal < 0``: until every finite key is).

    Keys are ``(k, k2)`` in lexicographic order, ``k2 = min(t, rhs)``: a bucket ``k`` is moved to
    a second level of buckets by ``k2`` when its turn comes (without it, a chain of neurons of one
    key, popped last first, is repaired again and again). Returns :data:`DONE`, or :data:`GROW`
    when keys beyond the buckets must be popped (grow them with :func:`regrow`, then call again).
    ``counts[0]`` += neurons popped, ``counts[1]`` += neurons that fired at a new time; it stops
    with :data:`BUDGET` between two buckets once it popped ``budget`` neurons.

    The queue operations of the helpers above are written out here: a helper taking arrays, inlined
    in these loops, costs reference counting on every call (several times the work itself).
    """
    S = (Q.shape[0] - 2) // 2
    S2 = S + 2  # the second level's first bucket
    offs = (off[0], off[1], off[2], off[3], off[4], off[5], off[6], off[7])
    cur = st[0]
    pops = 0
    fired = 0
    status = DONE
    while True:
        while cur < S and Q[cur] < 0:
            cur += 1
        done = goal >= 0 and qkey[goal] < 0
        kg = KINF
        if done:
            tg = np.int64(t[goal])
            kg = KINF if tg < 0 else (tg if hmode == 0 else tg - np.int64(dcell[goal]))
        if cur >= S:
            if Q[S] >= 0 and not (done and kg < S):
                status = GROW
            break
        if done and cur > kg:
            break
        if pops >= budget:
            status = BUDGET
            break
        # bucket cur goes to the second level, by k2; what is queued with key cur meanwhile joins it
        lo = cur  # lowest first-level bucket that may be non-empty
        act = cur
        n2 = 0
        c2 = S
        v = Q[cur]
        Q[cur] = -1
        while v >= 0:
            nv = qnxt[v]
            k2 = min(qk2[v], S - 1)  # (second-level buckets: k2 clipped; only the order suffers)
            b = S2 + k2
            h = Q[b]
            qnxt[v] = h
            qprv[v] = -1
            if h >= 0:
                qprv[h] = v
            Q[b] = v
            n2 += 1
            c2 = min(c2, k2)
            v = nv
        while n2 > 0:
            while Q[S2 + c2] < 0:
                c2 += 1
            u = Q[S2 + c2]
            nu = qnxt[u]  # (u heads its list)
            Q[S2 + c2] = nu
            if nu >= 0:
                qprv[nu] = -1
            qkey[u] = -1
            n2 -= 1
            pops += 1
            du = np.int64(dcell[u])
            m = KINF
            for d in range(8):
                tw = np.int64(t[u + offs[d]])
                m = min(m, tw if tw >= 0 else KINF)
            r = m + du if (m < KINF and du > 0) else KINF
            g = np.int64(t[u])
            g = g if g >= 0 else KINF
            if r < g:  # over-consistent: it fires earlier (or again); its successors may follow
                t[u] = r
                fired += 1
                for d in range(8):
                    s = u + offs[d]
                    ds = np.int64(dcell[s])
                    if ds == 0 or s == source:
                        continue
                    cand = r + ds
                    ks = qkey[s]
                    if ks >= 0:
                        if cand >= qk2[s]:
                            continue
                        # its k2 = min(t, rhs) falls to cand: unlink, then link again below
                        p = qprv[s]
                        n = qnxt[s]
                        if ks == act:
                            n2 -= 1
                        if p >= 0:
                            qnxt[p] = n
                        else:
                            Q[S2 + min(qk2[s], S - 1) if ks == act else _bucket(ks, S)] = n
                        if n >= 0:
                            qprv[n] = p
                    else:
                        ts = np.int64(t[s])
                        if ts >= 0 and cand >= ts:
                            continue
                    if hmode == 0:
                        k = cand
                    elif s == goal:
                        k = max(cand - ds, 0)
                    else:
                        x = np.int64(tb[s])
                        k = KINF if x < 0 else cand + x - np.int64(hd[s])
                    if k == act:
                        c = min(cand, S - 1)
                        b = S2 + c
                        n2 += 1
                        c2 = min(c2, c)
                    else:
                        b = _bucket(k, S)
                        lo = min(lo, k)
                    h = Q[b]
                    qnxt[s] = h
                    qprv[s] = -1
                    if h >= 0:
                        qprv[h] = s
                    Q[b] = s
                    qkey[s] = k
                    qk2[s] = cand
            elif r > g:  # under-consistent: its time is lost; it is queued again at its inputs' time
                t[u] = -1
                if r < KINF:
                    if hmode == 0:
                        k = r
                    elif u == goal:
                        k = r - du
                    else:
                        x = np.int64(tb[u])
                        k = KINF if x < 0 else r + x - np.int64(hd[u])
                    k = max(k, 0)
                    if k == act:  # (only the goal, whose key is clipped at 0; else k > act: h is consistent)
                        c = min(r, S - 1)
                        b = S2 + c
                        n2 += 1
                        c2 = min(c2, c)
                    else:
                        b = _bucket(k, S)
                        lo = min(lo, k)
                    h = Q[b]
                    qnxt[u] = h
                    qprv[u] = -1
                    if h >= 0:
                        qprv[h] = u
                    Q[b] = u
                    qkey[u] = k
                    qk2[u] = r
                for d in range(8):  # the neighbours that may have depended on it: UpdateVertex
                    s = u + offs[d]
                    ds = np.int64(dcell[s])
                    if ds == 0 or s == source:
                        continue
                    # its input time (or, queued, its second key) changes only if it came from u
                    ks = qkey[s]
                    if (qk2[s] if ks >= 0 else np.int64(t[s])) != g + ds:
                        continue
                    gs = np.int64(t[s])
                    m = KINF
                    for e in range(8):
                        tw = np.int64(t[s + offs[e]])
                        m = min(m, tw if tw >= 0 else KINF)
                    rs = m + ds if m < KINF else KINF
                    gs = gs if gs >= 0 else KINF
                    k2 = min(gs, rs)
                    k = -1
                    if gs != rs:
                        if hmode == 0:
                            k = k2
                        elif s == goal:
                            k = max(k2 - ds, 0)
                        else:
                            x = np.int64(tb[s])
                            k = KINF if x < 0 else k2 + x - np.int64(hd[s])
                        if ks == k and qk2[s] == k2:
                            continue
                    if ks >= 0:
                        p = qprv[s]
                        n = qnxt[s]
                        if ks == act:
                            n2 -= 1
                        if p >= 0:
                            qnxt[p] = n
                        else:
                            Q[S2 + min(qk2[s], S - 1) if ks == act else _bucket(ks, S)] = n
                        if n >= 0:
                            qprv[n] = p
                        qkey[s] = -1
                    if k < 0:
                        continue
                    if k == act:
                        c = min(k2, S - 1)
                        b = S2 + c
                        n2 += 1
                        c2 = min(c2, c)
                    else:
                        b = _bucket(k, S)
                        lo = min(lo, k)
                    h = Q[b]
                    qnxt[s] = h
                    qprv[s] = -1
                    if h >= 0:
                        qprv[h] = s
                    Q[b] = s
                    qkey[s] = k
                    qk2[s] = k2
        cur = min(cur, lo)
    st[0] = cur
    counts[0] += pops
    counts[1] += fired
    return status
