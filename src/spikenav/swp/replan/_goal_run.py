"""The popping loop of the goal-directed repair (LPA*'s ComputeShortestPath), compiled: the state,
keys and queue layout are described in :mod:`spikenav.swp.replan._goal_kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._queue import dlist_pop, dlist_push, dlist_unlink, list_take
from spikenav.swp._types import Int, IntArray
from spikenav.swp.replan._goal_kernels import BUDGET, DONE, GROW, KINF, _bucket, _key, _rhs


@njit(cache=True, inline="always")
def _queue_at(Q: IntArray, qnxt: IntArray, qprv: IntArray, qkey: IntArray, qk2: IntArray, S: Int, act: Int, v: Int,
              k: Int, k2: Int, n2: Int, c2: Int, lo: Int) -> tuple[Int, Int, Int]:
    """Queue ``v`` with key ``(k, k2)`` while :func:`run` pops key ``act``: on the second level if
    ``k`` is ``act``, else on the first. Returns the loop's new ``(n2, c2, lo)``.
    """
    if k == act:
        c = min(k2, S - 1)
        b = S + 2 + c
        n2 += 1
        c2 = min(c2, c)
    else:
        b = _bucket(k, S)
        lo = min(lo, k)
    dlist_push(Q, qnxt, qprv, b, v)
    qkey[v] = k
    qk2[v] = k2
    return n2, c2, lo


@njit(cache=True, inline="always")
def _dequeue(Q: IntArray, qnxt: IntArray, qprv: IntArray, qkey: IntArray, qk2: IntArray, S: Int, act: Int, v: Int
             ) -> Int:
    """Take queued ``v`` off its list while :func:`run` pops key ``act``; returns 1 if it was on the
    second level (one fewer neuron left there), else 0.
    """
    second = qkey[v] == act
    dlist_unlink(Q, qnxt, qprv, S + 2 + min(qk2[v], S - 1) if second else _bucket(qkey[v], S), v)
    qkey[v] = -1
    return 1 if second else 0


@njit(cache=True)
def run(t: IntArray, dcell: IntArray, off: IntArray, tb: IntArray, hd: IntArray, hmode: Int, goal: Int, Q: IntArray,
        qnxt: IntArray, qprv: IntArray, qkey: IntArray, qk2: IntArray, st: IntArray, source: Int, counts: IntArray,
        budget: Int) -> Int:
    """LPA*'s ComputeShortestPath until cell ``goal`` is settled (``goal < 0``: until every finite key is).

    Keys are ``(k, k2)`` in lexicographic order, ``k2 = min(t, rhs)``: a bucket ``k`` is moved to
    a second level of buckets by ``k2`` when its turn comes (without it, a chain of neurons of one
    key, popped last first, is repaired again and again). Returns :data:`DONE`, or :data:`GROW`
    when keys beyond the buckets must be popped (grow them with :func:`regrow`, then call again).
    ``counts[0]`` += neurons popped, ``counts[1]`` += neurons that fired at a new time; it stops
    with :data:`BUDGET` between two buckets once it popped ``budget`` neurons.

    One loop over the buckets, kept whole so that its state (``cur``, ``act``, ``n2``, ``c2``,
    ``lo``) stays in registers: hence its length.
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
        v = list_take(Q, cur)
        while v >= 0:
            nv = qnxt[v]
            k2 = min(qk2[v], S - 1)  # (second-level buckets: k2 clipped; only the order suffers)
            dlist_push(Q, qnxt, qprv, S2 + k2, v)
            n2 += 1
            c2 = min(c2, k2)
            v = nv
        while n2 > 0:
            while Q[S2 + c2] < 0:
                c2 += 1
            u = dlist_pop(Q, qnxt, qprv, S2 + c2)
            qkey[u] = -1
            n2 -= 1
            pops += 1
            r = _rhs(t, dcell, offs, u)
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
                    if qkey[s] >= 0:
                        if cand >= qk2[s]:
                            continue
                        n2 -= _dequeue(Q, qnxt, qprv, qkey, qk2, S, act, s)  # its k2 falls to cand: queued again
                    else:
                        ts = np.int64(t[s])
                        if ts >= 0 and cand >= ts:
                            continue
                    k = _key(tb, hd, dcell, hmode, goal, s, cand)
                    n2, c2, lo = _queue_at(Q, qnxt, qprv, qkey, qk2, S, act, s, k, cand, n2, c2, lo)
            elif r > g:  # under-consistent: its time is lost; it is queued again at its inputs' time
                t[u] = -1
                if r < KINF:
                    # (k is act only for the goal, whose key is clipped at 0; else k > act: h is consistent)
                    k = _key(tb, hd, dcell, hmode, goal, u, r)
                    n2, c2, lo = _queue_at(Q, qnxt, qprv, qkey, qk2, S, act, u, k, r, n2, c2, lo)
                for d in range(8):  # the neighbours that may have depended on it: UpdateVertex
                    s = u + offs[d]
                    ds = np.int64(dcell[s])
                    if ds == 0 or s == source:
                        continue
                    # its input time (or, queued, its second key) changes only if it came from u
                    ks = qkey[s]
                    if (qk2[s] if ks >= 0 else np.int64(t[s])) != g + ds:
                        continue
                    rs = _rhs(t, dcell, offs, s)
                    gs = np.int64(t[s])
                    gs = gs if gs >= 0 else KINF
                    k2 = min(gs, rs)
                    k = -1
                    if gs != rs:
                        k = _key(tb, hd, dcell, hmode, goal, s, k2)
                        if ks == k and qk2[s] == k2:
                            continue
                    if ks >= 0:
                        n2 -= _dequeue(Q, qnxt, qprv, qkey, qk2, S, act, s)
                    if k >= 0:
                        n2, c2, lo = _queue_at(Q, qnxt, qprv, qkey, qk2, S, act, s, k, k2, n2, c2, lo)
        cur = min(cur, lo)
    st[0] = cur
    counts[0] += pops
    counts[1] += fired
    return status
