"""The popping loop of the goal-directed repair (LPA*'s ComputeShortestPath), compiled: the state,
keys and queue layout are described in :mod:`spikenav.swp.replan._goal_kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spikenav.swp._types import Int, IntArray
from spikenav.swp.replan._goal_kernels import BUDGET, DONE, GROW, KINF, bucket_of


# Written out, not shared: the repair state's parameters one by one, as in the other kernels here
# (compiled kernels take arrays, not a record; Replanner._qargs binds them once).
@njit(cache=True)
def run(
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
    counts: IntArray,
    budget: Int,
) -> Int:
    """LPA*'s ComputeShortestPath until cell ``goal`` is settled (``goal < 0``: until every finite key is).

    Keys are ``(k, k2)`` in lexicographic order, ``k2 = min(t, rhs)``: a bucket ``k`` is moved to
    a second level of buckets by ``k2`` when its turn comes (without it, a chain of neurons of one
    key, popped last first, is repaired again and again). Returns :data:`DONE`, or :data:`GROW`
    when keys beyond the buckets must be popped (grow them with :func:`regrow`, then call again).
    ``counts[0]`` += neurons popped, ``counts[1]`` += neurons that fired at a new time; it stops
    with :data:`BUDGET` between two buckets once it popped ``budget`` neurons.

    One function, over 80 lines, and the queue operations of :mod:`spikenav.swp._queue` and
    :mod:`~spikenav.swp.replan._goal_kernels` written out here, not called: a helper taking arrays,
    inlined in these loops, costs reference counting on every call (measured: the repair of a
    100-cell patch on a 600 x 600 map takes 2-3x as long with the helpers inlined). The repeated
    link/unlink blocks below are those operations.
    """
    S: Int = (Q.shape[0] - 2) // 2
    S2 = S + 2  # the second level's first bucket
    b: Int  # a bucket (of either level)
    k: Int  # a neuron's first key
    c: Int  # a second-level bucket
    c2: Int  # lowest second-level bucket that may be non-empty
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
                        # Written out, not shared: the unlink (_goal_kernels._unlink), as in its other place here.
                        p = qprv[s]
                        n = qnxt[s]
                        if ks == act:
                            n2 -= 1
                        if p >= 0:
                            qnxt[p] = n
                        else:
                            Q[S2 + min(qk2[s], S - 1) if ks == act else bucket_of(ks, S)] = n
                        if n >= 0:
                            qprv[n] = p
                    else:
                        ts = np.int64(t[s])
                        if ts >= 0 and cand >= ts:
                            continue
                    # Written out, not shared: the key, its bucket and the link (_goal_kernels._link), as in
                    # the two other places a neuron is queued here (see the docstring: helpers cost 2-3x).
                    if hmode == 0:
                        k = cand
                    elif s == goal:
                        k = max(cand - ds, np.int64(0))
                    else:
                        x = np.int64(tb[s])
                        k = KINF if x < 0 else cand + x - np.int64(hd[s])
                    if k == act:
                        c = min(cand, S - 1)
                        b = S2 + c
                        n2 += 1
                        c2 = min(c2, c)
                    else:
                        b = bucket_of(k, S)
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
                    # Written out, not shared: the key, its bucket and the link (_goal_kernels._link), as in
                    # the two other places a neuron is queued here (see the docstring: helpers cost 2-3x).
                    if hmode == 0:
                        k = r
                    elif u == goal:
                        k = r - du
                    else:
                        x = np.int64(tb[u])
                        k = KINF if x < 0 else r + x - np.int64(hd[u])
                    k = max(k, np.int64(0))
                    if k == act:  # (only the goal, whose key is clipped at 0; else k > act: h is consistent)
                        c = min(r, S - 1)
                        b = S2 + c
                        n2 += 1
                        c2 = min(c2, c)
                    else:
                        b = bucket_of(k, S)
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
                        # Written out, not shared: the key, its bucket and the link (_goal_kernels._link), as in
                        # the two other places a neuron is queued here (see the docstring: helpers cost 2-3x).
                        if hmode == 0:
                            k = k2
                        elif s == goal:
                            k = max(k2 - ds, np.int64(0))
                        else:
                            x = np.int64(tb[s])
                            k = KINF if x < 0 else k2 + x - np.int64(hd[s])
                        if ks == k and qk2[s] == k2:
                            continue
                    if ks >= 0:
                        # Written out, not shared: the unlink (_goal_kernels._unlink), as in its other place here.
                        p = qprv[s]
                        n = qnxt[s]
                        if ks == act:
                            n2 -= 1
                        if p >= 0:
                            qnxt[p] = n
                        else:
                            Q[S2 + min(qk2[s], S - 1) if ks == act else bucket_of(ks, S)] = n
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
                        b = bucket_of(k, S)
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
