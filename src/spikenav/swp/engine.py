"""Event-driven SWP engine (numba): the wavefront's first-spike times, event by event.

A neuron at rest fires on its first input, so the first-spike time of every neuron is the
least total delay from the start (see :mod:`spikenav.swp.dynamics` for the literal
time-stepped equations this must agree with). The engine therefore never steps through idle
time: it keeps a bucket queue (Dial's algorithm) indexed by arrival time modulo
``max_delay + 1``, which is exact for integer delays, and touches each synapse at most once.

While the wave spreads it also records, for the causal readout, the *cause* of each spike: of
the neighbours ``j`` with ``t_j + D_ji = t_i``, the one whose own least-delay route from the
start is shortest in metres, then the lowest id. Tracing causes back from the goal gives the
least-delay path, and among those the shortest.

Modes
-----
* :func:`query` - stop when the goal fires (the whole goal time step is completed, so every
  neuron firing together with the goal is in the table, as in the time-stepped model);
* :func:`full_wave` - run until no spike is in flight: every first-spike time from one source;
* :func:`batch_waves` - full waves from many sources, in parallel over sources.

Spikes re-emitted by neurons that fire again (see :mod:`~spikenav.swp.dynamics`) never change
a first-spike time, so the engine does not simulate them.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

#: Two route lengths closer than this (metres) count as equal when choosing a spike's cause,
#: so that float rounding of equal sums cannot decide between equally long routes.
LENGTH_TOL_M = 1e-9

_NO_TIME = -1


@intrinsic
def _prefetch(typingctx, arr, idx):
    """Hint the CPU to fetch ``arr[idx]`` into cache (LLVM ``prefetch``; no effect on results)."""
    sig = types.void(arr, idx)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]])
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])  # read, high locality, data
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, nogil=True)
def _wave(indptr, indices, delays, elen, source, goal, max_delay, t_first, parent, length, state, nxt, prv, heads):
    """Core bucket-queue wave. ``goal < 0`` runs a full wave. Returns (goal_time, spikes, last_time).

    Work arrays are overwritten; they are passed in so repeated queries allocate nothing.
    ``t_first`` doubles as the tentative arrival time while a neuron waits in a bucket;
    ``state`` is 0 (no spike on its way), 1 (in a bucket) or 2 (fired). Each waiting neuron
    sits in exactly one bucket (a doubly linked list threaded through ``nxt``/``prv``), so a
    neuron whose arrival time improves is moved, not duplicated: no stale entries, and the
    queue needs ``O(n + max_delay)`` memory whatever the number of synapses.
    """
    n = t_first.shape[0]
    nb = max_delay + 1
    has_len = elen.shape[0] > 0  # no lengths: every route counts as equally long
    for i in range(n):
        state[i] = 0
    for b in range(nb):
        heads[b] = -1
    t_first[source] = 0
    parent[source] = -1
    length[source] = 0.0
    state[source] = 1
    nxt[source] = -1
    prv[source] = -1
    heads[0] = source
    pending = 1  # neurons waiting in buckets
    t = 0
    b = 0  # == t % nb
    spikes = 0
    goal_time = -1
    while pending > 0:
        i = heads[b]
        heads[b] = -1
        while i >= 0:
            nx = nxt[i]
            pending -= 1
            state[i] = 2
            spikes += 1
            if i == goal:
                goal_time = t
            if goal_time < 0:
                li = length[i]
                for k in range(indptr[i], indptr[i + 1]):
                    j = indices[k]
                    sj = state[j]
                    if sj == 2:
                        continue
                    tj = t + delays[k]
                    lj = li + elen[k] if has_len else 0.0
                    if sj == 0:
                        state[j] = 1
                        pending += 1
                        # j fires in a few steps: start fetching its synapses now.
                        kj = indptr[j]
                        _prefetch(indices, kj)
                        _prefetch(delays, kj)
                        if has_len:
                            _prefetch(elen, kj)
                    else:
                        tt = t_first[j]
                        if tj > tt:
                            continue
                        if tj == tt:
                            d = lj - length[j]
                            if d < -LENGTH_TOL_M or (d <= LENGTH_TOL_M and i < parent[j]):
                                parent[j] = i
                                length[j] = lj
                            continue
                        # strictly earlier: unlink from its bucket
                        p = prv[j]
                        q = nxt[j]
                        if p >= 0:
                            nxt[p] = q
                        else:
                            ob = b + (tt - t)
                            if ob >= nb:
                                ob -= nb
                            heads[ob] = q
                        if q >= 0:
                            prv[q] = p
                    t_first[j] = tj
                    parent[j] = i
                    length[j] = lj
                    bj = b + (tj - t)
                    if bj >= nb:
                        bj -= nb
                    h = heads[bj]
                    nxt[j] = h
                    prv[j] = -1
                    if h >= 0:
                        prv[h] = j
                    heads[bj] = j
            i = nx
        if goal_time >= 0:
            break
        t += 1
        b += 1
        if b == nb:
            b = 0
    # Neurons that never fired: no first-spike time; those never reached: no cause.
    for i in range(n):
        s = state[i]
        if s != 2:
            t_first[i] = _NO_TIME
            if s == 0:
                parent[i] = -1
    return goal_time, spikes, t


class Workspace:
    """Preallocated work arrays for repeated queries on graphs of up to ``n`` nodes / ``m`` edges.

    ``t_first`` (first-spike times, -1 = not fired), ``parent`` (causes) and ``length``
    (metres of each neuron's causal route) hold the last wave's results. The bucket queue
    needs ``O(n + max_delay)`` memory; ``m`` is accepted for compatibility and not needed.
    """

    __slots__ = ("t_first", "parent", "length", "state", "nxt", "prv", "heads", "path")

    def __init__(self, n: int, m: int, max_delay: int):
        self.t_first = np.empty(n, np.int64)
        self.parent = np.empty(n, np.int64)
        self.length = np.empty(n, np.float64)
        self.state = np.empty(n, np.uint8)
        self.nxt = np.empty(n, np.int64)
        self.prv = np.empty(n, np.int64)
        self.heads = np.empty(max(int(max_delay), 1) + 1, np.int64)
        self.path = np.empty(max(n, 1), np.int64)

    @property
    def max_delay(self) -> int:
        return len(self.heads) - 1

    def fits(self, n: int, max_delay: int) -> bool:
        return len(self.t_first) == n and len(self.heads) > max_delay

    def arrays(self) -> tuple:
        """The work arrays in :func:`_wave`'s argument order (after ``max_delay``)."""
        return (self.t_first, self.parent, self.length, self.state, self.nxt, self.prv, self.heads)


def _check(indptr, indices, delays):
    if len(delays) != len(indices):
        raise ValueError(f"one delay per edge expected ({len(indices)}), got {len(delays)}")
    if len(delays) and int(np.min(delays)) < 1:
        raise ValueError("SWP delays are integers >= 1")


@njit(cache=True)
def _trace(parent, source, goal, out):
    """Follow causes from goal to source into ``out``; returns the path length in nodes."""
    k = 0
    i = goal
    while i != source:
        out[k] = i
        k += 1
        i = parent[i]
    out[k] = source
    k += 1
    # reverse in place: start first
    for a in range(k // 2):
        tmp = out[a]
        out[a] = out[k - 1 - a]
        out[k - 1 - a] = tmp
    return k


def query(indptr, indices, delays, elen, source: int, goal: int, workspace: Workspace | None = None):
    """Run a wave from ``source`` until ``goal`` fires.

    Returns
    -------
    goal_time : int
        The goal's first-spike time, or -1 if it can never fire.
    spikes : int
        Neurons that fired up to and including the goal's time step.
    ws : Workspace
        ``ws.t_first`` (first-spike times, -1 = not fired) and ``ws.parent`` (causes).
    """
    n = len(indptr) - 1
    max_delay = int(delays.max()) if len(delays) else 1
    ws = workspace
    if ws is None or not ws.fits(n, max_delay):
        ws = Workspace(n, len(indices), max_delay)
    goal_time, spikes, _ = _wave(
        indptr, indices, delays, elen, int(source), int(goal), ws.max_delay, *ws.arrays()
    )
    return int(goal_time), int(spikes), ws


@njit(cache=True, nogil=True)
def _plan(indptr, indices, delays, elen, source, goal, max_delay, t_first, parent, length, state, nxt, prv, heads, out):
    """Wave until ``goal`` fires, then trace its causes into ``out``; returns the path's node count (0: no path)."""
    goal_time, _, _ = _wave(indptr, indices, delays, elen, source, goal, max_delay, t_first, parent, length, state, nxt, prv, heads)
    if goal_time < 0:
        return 0
    return _trace(parent, source, goal, out)


def _compact_delays(delays: np.ndarray) -> np.ndarray:
    top = int(delays.max()) if len(delays) else 1
    for dt in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dt).max:
            return delays.astype(dt)
    return delays


class PathQuery:
    """Repeated SWP queries on one fixed graph: wave and causal trace in one compiled call.

    The arrays are checked and converted once, here (to the narrowest integer types that
    hold them: less memory traffic on large graphs; the results are the same); each call then
    costs one compiled function call. Calling ``pq(source, goal)`` returns the node path,
    start first, as a new array, or raises :class:`~spikenav.errors.NoPathError`;
    :meth:`wave` runs a full wave. After a call, ``workspace`` holds that wave's first-spike
    times (``t_first``) and causes (``parent``).

    Parameters
    ----------
    indptr, indices, delays : CSR graph and integer delays >= 1.
    elen : optional per-edge lengths (metres) for the causal tie-break; None = ties go to the
        lowest id.
    """

    __slots__ = ("indptr", "indices", "delays", "elen", "n", "workspace", "_args", "_out")

    def __init__(self, indptr, indices, delays, elen=None):
        indptr = np.ascontiguousarray(indptr, dtype=np.int64)
        indices = np.ascontiguousarray(indices, dtype=np.int64)
        delays = np.ascontiguousarray(delays, dtype=np.int64)
        _check(indptr, indices, delays)
        self.n = n = len(indptr) - 1
        self.indptr = indptr
        self.indices = indices.astype(np.int32) if n < 2**31 - 1 else indices
        self.delays = _compact_delays(delays)
        self.elen = np.zeros(0) if elen is None else np.ascontiguousarray(elen, dtype=np.float64)
        if elen is not None and len(self.elen) != len(indices):
            raise ValueError(f"one edge length per edge expected ({len(indices)}), got {len(self.elen)}")
        max_delay = int(delays.max()) if len(delays) else 1
        ws = self.workspace = Workspace(n, len(indices), max_delay)
        self._out = ws.path
        self._args = (ws.max_delay, *ws.arrays(), ws.path)

    def __call__(self, source: int, goal: int) -> np.ndarray:
        if not (0 <= source < self.n and 0 <= goal < self.n):
            raise ValueError("source/goal out of range")
        k = _plan(self.indptr, self.indices, self.delays, self.elen, source, goal, *self._args)
        if k == 0:
            from ..errors import NoPathError

            raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
        return self._out[:k].copy()

    def wave(self, source: int, goal: int = -1) -> tuple[int, int]:
        """Run a wave (full when ``goal < 0``); returns ``(goal_time, spikes)``.

        The first-spike times and causes are left in ``workspace`` (not copied).
        """
        if not 0 <= source < self.n:
            raise ValueError("source out of range")
        goal_time, spikes, _ = _wave(self.indptr, self.indices, self.delays, self.elen, source, goal, *self._args[:-1])
        return int(goal_time), int(spikes)


def full_wave(indptr, indices, delays, source: int, elen=None):
    """Every neuron's first-spike time for a wave started at ``source`` (-1: never fires).

    Returns ``(t_first, parent)``; ``parent`` holds the causal readout's causes.
    """
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    delays = np.ascontiguousarray(delays, dtype=np.int64)
    _check(indptr, indices, delays)
    if elen is None:
        elen = np.zeros(0)  # no lengths: ties go to the lowest id, as with all-zero lengths
    n = len(indptr) - 1
    ws = Workspace(n, len(indices), int(delays.max()) if len(delays) else 1)
    _wave(indptr, indices, delays, np.ascontiguousarray(elen, np.float64), int(source), -1, ws.max_delay, *ws.arrays())
    return ws.t_first, ws.parent


@njit(cache=True, parallel=True)
def _batch(indptr, indices, delays, elen, sources, max_delay, out_t, out_parent):
    n = indptr.shape[0] - 1
    for s in prange(sources.shape[0]):
        length = np.empty(n, np.float64)
        state = np.empty(n, np.uint8)
        nxt = np.empty(n, np.int64)
        prv = np.empty(n, np.int64)
        heads = np.empty(max_delay + 1, np.int64)
        _wave(indptr, indices, delays, elen, sources[s], -1, max_delay, out_t[s], out_parent[s], length, state, nxt, prv, heads)


def batch_waves(indptr, indices, delays, sources, elen=None):
    """Full waves from each of ``sources`` (parallel over sources).

    Returns ``(t_first, parent)``, both ``(len(sources), n)``.
    """
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    delays = np.ascontiguousarray(delays, dtype=np.int64)
    _check(indptr, indices, delays)
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    n = len(indptr) - 1
    elen = np.zeros(0) if elen is None else np.ascontiguousarray(elen, np.float64)
    out_t = np.empty((len(sources), n), np.int64)
    out_parent = np.empty((len(sources), n), np.int64)
    _batch(indptr, indices, delays, elen, sources, int(delays.max()) if len(delays) else 1, out_t, out_parent)
    return out_t, out_parent
