"""Event-driven SWP engine (numba): the wavefront's first-spike times, event by event.

A neuron at rest fires on its first input, so the first-spike time of every neuron is the
least total delay from the start (see :mod:`spikenav.swp.dynamics` for the literal
time-stepped equations this must agree with). The engine therefore never steps through idle
time: it keeps a bucket queue (Dial's algorithm) indexed by arrival time modulo a power of two
above ``max_delay``, which is exact for integer delays, and touches each synapse at most once.

While the wave spreads it also records, for the causal readout, the *cause* of each spike: of
the neighbours ``j`` with ``t_j + D_ji = t_i``, the one whose own least-delay route from the
start is shortest in metres, then the lowest id. Tracing causes back from the goal gives the
least-delay path, and among those the shortest.

Modes
-----
* :func:`query` - stop when the goal fires (the whole goal time step is completed, so every
  neuron firing together with the goal is in the table, as in the time-stepped model);
* :func:`full_wave` - run until no spike is in flight: every first-spike time from one source
  (:meth:`PathQuery.times`: the same times without the causal bookkeeping);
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


#: The bucket queue stores waiting neurons in blocks of this many entries (a power of two).
_BLOCK_LOG = 6
_BLOCK = 1 << _BLOCK_LOG
_BLOCK_MASK = _BLOCK - 1
#: Tentative time of a neuron no spike is on its way to (larger than any arrival time).
_UNREACHED = 1 << 62


def _bucket_mask(max_delay: int) -> int:
    """``nb - 1`` for the ``nb`` buckets of a wave: the least power of two above ``max_delay``."""
    return (1 << max(int(max_delay), 1).bit_length()) - 1


def _queue_blocks(n: int, mask: int) -> int:
    """Blocks that always suffice while no neuron's arrival time improves after it is queued
    (each neuron waits in at most one bucket, each bucket has one partly filled block)."""
    return n // _BLOCK + min(mask + 1, max(n, 1)) + 2


@njit(cache=True, nogil=True)
def _wave(indptr, indices, delays, shift, elen, source, goal, mask, t_first, parent, length, pool, link, tail):
    """Core bucket-queue wave. ``goal < 0`` runs a full wave. Returns (goal_time, spikes, last_time).

    Synapse ``k`` goes to ``indices[k]`` with delay ``delays[k]``; with ``delays=None`` the
    synapses are packed, ``indices[k] = (target << shift) | delay`` (one array to stream
    instead of two: see :class:`PathQuery`). ``shift`` is ignored when ``delays`` is given.

    ``spikes < 0`` means the queue's block pool (``link``) was too small: the results are
    invalid; run again with a larger pool (:meth:`Workspace.grow`).

    Work arrays are overwritten; they are passed in so repeated queries allocate nothing.
    ``t_first`` doubles as the tentative arrival time while a neuron waits in a bucket
    (:data:`_UNREACHED`: no spike on its way). There are ``mask + 1`` buckets (a power of two
    above the largest delay, so a bucket only ever holds one arrival time: ``t & mask``). Each
    bucket is a stack of contiguous blocks of :data:`_BLOCK` neuron ids in ``pool``; ``tail[b]``
    is one past its last entry (0: empty), ``link`` chains a bucket's blocks (and the free
    blocks). A neuron whose arrival time improves is pushed again and its old entry is skipped
    when popped (its time no longer matches). Buckets are popped last in, first out: the same
    order as a linked-list bucket whose neurons are moved on improvement, so the causes chosen
    among equally good candidates are those of that queue.
    """
    n = t_first.shape[0]
    nb = mask + 1
    nblocks = link.shape[0]
    has_len = elen.shape[0] > 0  # no lengths: every route counts as equally long
    dmask = (1 << shift) - 1
    for i in range(n):
        t_first[i] = _UNREACHED
    for b in range(nb):
        tail[b] = 0
    t_first[source] = 0
    parent[source] = -1
    length[source] = 0.0
    link[0] = -1
    pool[0] = source
    tail[0] = 1
    nused = 1  # blocks ever handed out
    free_head = -1  # freed blocks, chained through link
    pending = 1  # entries waiting in buckets (stale ones included)
    t = 0
    spikes = 0
    goal_time = -1
    while pending > 0:
        b = t & mask
        p = tail[b]
        if p > 0:
            tail[b] = 0  # delays >= 1: nothing is pushed into the bucket being popped
            while p > 0:
                blk = (p - 1) >> _BLOCK_LOG
                first = blk << _BLOCK_LOG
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
                            if tt == _UNREACHED:
                                # j fires in a few steps: start fetching its synapses now.
                                kj = indptr[j]
                                _prefetch(indices, kj)
                                if delays is not None:
                                    _prefetch(delays, kj)
                                _prefetch(elen, kj)
                            t_first[j] = tj
                            parent[j] = i
                            length[j] = lj
                            bj = tj & mask
                            pj = tail[bj]
                            if (pj & _BLOCK_MASK) == 0:  # empty bucket or full block: take a block
                                if free_head >= 0:
                                    nbk = free_head
                                    free_head = link[nbk]
                                elif nused < nblocks:
                                    nbk = nused
                                    nused += 1
                                else:
                                    return goal_time, -1, t
                                link[nbk] = ((pj - 1) >> _BLOCK_LOG) if pj > 0 else -1
                                pj = nbk << _BLOCK_LOG
                            pool[pj] = j
                            tail[bj] = pj + 1
                            pending += 1
                        continue
                    # No lengths: every route is equally long (0 m), ties go to the lowest id;
                    # ``length`` is not touched here (zeroed once at the end).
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
                            if i < parent[j]:  # noqa: PLR1730  (write only when it changes)
                                parent[j] = i
                            continue
                        if tt == _UNREACHED:
                            kj = indptr[j]
                            _prefetch(indices, kj)
                            if delays is not None:
                                _prefetch(delays, kj)
                        t_first[j] = tj
                        parent[j] = i
                        bj = tj & mask
                        pj = tail[bj]
                        if (pj & _BLOCK_MASK) == 0:  # empty bucket or full block: take a block
                            if free_head >= 0:
                                nbk = free_head
                                free_head = link[nbk]
                            elif nused < nblocks:
                                nbk = nused
                                nused += 1
                            else:
                                return goal_time, -1, t
                            link[nbk] = ((pj - 1) >> _BLOCK_LOG) if pj > 0 else -1
                            pj = nbk << _BLOCK_LOG
                        pool[pj] = j
                        tail[bj] = pj + 1
                        pending += 1
                link[blk] = free_head
                free_head = blk
                p = ((prev + 1) << _BLOCK_LOG) if prev >= 0 else 0
        if goal_time >= 0:
            break
        t += 1
    # Neurons that never fired: no first-spike time; those never reached: no cause.
    for i in range(n):
        ti = t_first[i]
        if ti > t:
            if ti == _UNREACHED:
                parent[i] = -1
            t_first[i] = _NO_TIME
        if not has_len:
            length[i] = 0.0
    return goal_time, spikes, t


@njit(cache=True, nogil=True)
def _wave_times(indptr, indices, delays, shift, source, mask, t_first, pool, link, tail):
    """Full wave that records first-spike times only (no causes, no route lengths).

    Synapses (``indices``, ``delays``, ``shift``) and queue as in :func:`_wave`.
    Returns (spikes, last_time); ``spikes < 0``: pool too small.
    """
    n = t_first.shape[0]
    nb = mask + 1
    nblocks = link.shape[0]
    dmask = (1 << shift) - 1
    for i in range(n):
        t_first[i] = _UNREACHED
    for b in range(nb):
        tail[b] = 0
    t_first[source] = 0
    link[0] = -1
    pool[0] = source
    tail[0] = 1
    nused = 1
    free_head = -1
    pending = 1
    t = 0
    spikes = 0
    while pending > 0:
        b = t & mask
        p = tail[b]
        if p > 0:
            tail[b] = 0
            while p > 0:
                blk = (p - 1) >> _BLOCK_LOG
                first = blk << _BLOCK_LOG
                prev = link[blk]
                pending -= p - first
                for q in range(p - 1, first - 1, -1):
                    i = pool[q]
                    if t_first[i] != t:
                        continue
                    spikes += 1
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
                        if tt == _UNREACHED:
                            kj = indptr[j]
                            _prefetch(indices, kj)
                            if delays is not None:
                                _prefetch(delays, kj)
                        t_first[j] = tj
                        bj = tj & mask
                        pj = tail[bj]
                        if (pj & _BLOCK_MASK) == 0:
                            if free_head >= 0:
                                nbk = free_head
                                free_head = link[nbk]
                            elif nused < nblocks:
                                nbk = nused
                                nused += 1
                            else:
                                return -1, t
                            link[nbk] = ((pj - 1) >> _BLOCK_LOG) if pj > 0 else -1
                            pj = nbk << _BLOCK_LOG
                        pool[pj] = j
                        tail[bj] = pj + 1
                        pending += 1
                link[blk] = free_head
                free_head = blk
                p = ((prev + 1) << _BLOCK_LOG) if prev >= 0 else 0
        t += 1
    for i in range(n):
        if t_first[i] == _UNREACHED:
            t_first[i] = _NO_TIME
    return spikes, t


@njit(cache=True, nogil=True)
def _full_wave_alloc(indptr, indices, delays, shift, elen, source, mask, t_first, parent, length):
    """:func:`_wave` (full) with its own queue, enlarged until it suffices (for parallel kernels)."""
    n = t_first.shape[0]
    nblocks = n // _BLOCK + min(mask + 1, max(n, 1)) + 2
    tail = np.empty(mask + 1, np.int64)
    while True:
        pool = np.empty(nblocks << _BLOCK_LOG, indices.dtype)
        link = np.empty(nblocks, np.int64)
        _, spikes, _ = _wave(indptr, indices, delays, shift, elen, source, -1, mask, t_first, parent, length, pool, link,
                             tail)
        if spikes >= 0:
            return spikes
        nblocks *= 2


class Workspace:
    """Preallocated work arrays for repeated queries on graphs of up to ``n`` nodes / ``m`` edges.

    ``t_first`` (first-spike times, -1 = not fired), ``parent`` (causes) and ``length``
    (metres of each neuron's causal route) hold the last wave's results. The bucket queue
    needs ``O(n + max_delay)`` memory (more only if arrival times improve after queuing, when
    it grows as needed); ``m`` is accepted for compatibility and not needed.
    """

    __slots__ = ("t_first", "parent", "length", "pool", "link", "tail", "path", "_max_delay")

    def __init__(self, n: int, m: int, max_delay: int):
        self._max_delay = max(int(max_delay), 1)
        mask = _bucket_mask(self._max_delay)
        self.t_first = np.empty(n, np.int64)
        self.parent = np.empty(n, np.int64)
        self.length = np.empty(n, np.float64)
        self.tail = np.empty(mask + 1, np.int64)
        self._alloc_queue(_queue_blocks(n, mask), np.int32 if n < 2**31 - 1 else np.int64)
        self.path = np.empty(max(n, 1), np.int64)

    def _alloc_queue(self, nblocks: int, dtype) -> None:
        self.pool = np.empty(nblocks << _BLOCK_LOG, dtype)
        self.link = np.empty(nblocks, np.int64)

    @property
    def max_delay(self) -> int:
        return self._max_delay

    @property
    def mask(self) -> int:
        """Bucket index mask (``buckets - 1``), :func:`_wave`'s argument before the arrays."""
        return len(self.tail) - 1

    def fits(self, n: int, max_delay: int) -> bool:
        return len(self.t_first) == n and self._max_delay >= max_delay

    def grow(self) -> None:
        """Double the queue's block pool (after a wave reported it too small)."""
        self._alloc_queue(2 * len(self.link), self.pool.dtype)

    def arrays(self) -> tuple:
        """The work arrays in :func:`_wave`'s argument order (after ``mask``)."""
        return (self.t_first, self.parent, self.length, self.pool, self.link, self.tail)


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
    reverse_prefix(out, k)  # start first
    return k


@njit(cache=True, inline="always")
def reverse_prefix(out, k):
    """Reverse ``out[:k]`` in place (trace-backs run goal to start)."""
    for a in range(k // 2):
        tmp = out[a]
        out[a] = out[k - 1 - a]
        out[k - 1 - a] = tmp


def _run_wave(indptr, indices, delays, elen, source: int, goal: int, ws: Workspace) -> tuple[int, int]:
    """:func:`_wave` on ``ws``, enlarging its queue until it suffices; returns (goal_time, spikes)."""
    while True:
        goal_time, spikes, _ = _wave(indptr, indices, delays, 0, elen, source, goal, ws.mask, *ws.arrays())
        if spikes >= 0:
            return int(goal_time), int(spikes)
        ws.grow()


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
    goal_time, spikes = _run_wave(indptr, indices, delays, elen, int(source), int(goal), ws)
    return goal_time, spikes, ws


@njit(cache=True, nogil=True)
def _plan(indptr, indices, delays, shift, elen, source, goal, mask, t_first, parent, length, pool, link, tail, out):
    """Wave until ``goal`` fires, then trace its causes into ``out``; returns the path's node count (0: no path).

    -1: the queue was too small (see :func:`_wave`); enlarge it and call again.
    """
    goal_time, spikes, _ = _wave(indptr, indices, delays, shift, elen, source, goal, mask, t_first, parent, length, pool,
                                 link, tail)
    if spikes < 0:
        return -1
    if goal_time < 0:
        return 0
    return _trace(parent, source, goal, out)


def _compact_delays(delays: np.ndarray) -> np.ndarray:
    top = int(delays.max()) if len(delays) else 1
    for dt in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dt).max:
            return delays.astype(dt)
    return delays


def _pack_synapses(indices: np.ndarray, delays: np.ndarray, n: int):
    """``(syn, delays_or_None, shift)`` for the kernels: ``(target << shift) | delay`` in one
    uint32 per synapse when that fits (one array to stream per neuron instead of two), else the
    narrowest separate arrays (``shift`` unused)."""
    top = int(delays.max()) if len(delays) else 1
    shift = max(top, 1).bit_length()
    if max(n - 1, 1).bit_length() + shift <= 32:
        return (indices.astype(np.uint32) << np.uint32(shift)) | delays.astype(np.uint32), None, shift
    return (indices.astype(np.int32) if n < 2**31 - 1 else indices), _compact_delays(delays), 0


class PathQuery:
    """Repeated SWP queries on one fixed graph: wave and causal trace in one compiled call.

    The arrays are checked and converted once, here (to the narrowest integer types that
    hold them: less memory traffic on large graphs; the results are the same; a synapse's
    target and delay share one 32-bit word when they fit); each call then
    costs one compiled function call. Calling ``pq(source, goal)`` returns the node path,
    start first, as a new array, or raises :class:`~spikenav.errors.NoPathError`;
    :meth:`wave` runs a full wave, :meth:`times` a full wave that records first-spike times
    only. After a call, ``workspace`` holds that wave's first-spike times (``t_first``) and
    causes (``parent``; not after :meth:`times`).

    Parameters
    ----------
    indptr, indices, delays : CSR graph and integer delays >= 1.
    elen : optional per-edge lengths (metres) for the causal tie-break; None = ties go to the
        lowest id.
    """

    __slots__ = ("indptr", "elen", "n", "workspace", "_syn", "_delays", "_shift", "_pre", "_args", "_out")

    def __init__(self, indptr, indices, delays, elen=None):
        indptr = np.ascontiguousarray(indptr, dtype=np.int64)
        indices = np.ascontiguousarray(indices, dtype=np.int64)
        delays = np.ascontiguousarray(delays, dtype=np.int64)
        _check(indptr, indices, delays)
        self.n = n = len(indptr) - 1
        self.indptr = indptr
        self._syn, self._delays, self._shift = _pack_synapses(indices, delays, n)
        self.elen = np.zeros(0) if elen is None else np.ascontiguousarray(elen, dtype=np.float64)
        if elen is not None and len(self.elen) != len(indices):
            raise ValueError(f"one edge length per edge expected ({len(indices)}), got {len(self.elen)}")
        max_delay = int(delays.max()) if len(delays) else 1
        self.workspace = Workspace(n, len(indices), max_delay)
        self._pre = (self.indptr, self._syn, self._delays, self._shift, self.elen)
        self._bind()

    @property
    def indices(self) -> np.ndarray:
        """Each synapse's target (a decoded copy when the synapses are packed)."""
        if self._delays is None:
            return (self._syn >> np.uint32(self._shift)).astype(np.int32)
        return self._syn

    @property
    def delays(self) -> np.ndarray:
        """Each synapse's delay (a decoded copy when the synapses are packed)."""
        if self._delays is None:
            return _compact_delays((self._syn & np.uint32((1 << self._shift) - 1)).astype(np.int64))
        return self._delays

    def _bind(self) -> None:
        ws = self.workspace
        self._out = ws.path
        self._args = (ws.mask, *ws.arrays(), ws.path)

    def _grow(self) -> None:
        self.workspace.grow()
        self._bind()

    def __call__(self, source: int, goal: int) -> np.ndarray:
        if not (0 <= source < self.n and 0 <= goal < self.n):
            raise ValueError("source/goal out of range")
        k = _plan(*self._pre, source, goal, *self._args)
        while k < 0:
            self._grow()
            k = _plan(*self._pre, source, goal, *self._args)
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
        while True:
            goal_time, spikes, _ = _wave(*self._pre, source, goal, *self._args[:-1])
            if spikes >= 0:
                return int(goal_time), int(spikes)
            self._grow()

    def times(self, source: int) -> int:
        """Full wave recording every neuron's first-spike time only (no causes); returns the spike count.

        The times are left in ``workspace.t_first`` (-1: never fires), equal to those of
        :meth:`wave`; ``workspace.parent`` is not touched.
        """
        if not 0 <= source < self.n:
            raise ValueError("source out of range")
        ws = self.workspace
        while True:
            spikes, _ = _wave_times(self.indptr, self._syn, self._delays, self._shift, source, ws.mask, ws.t_first,
                                    ws.pool, ws.link, ws.tail)
            if spikes >= 0:
                return int(spikes)
            self._grow()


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
    _run_wave(indptr, indices, delays, np.ascontiguousarray(elen, np.float64), int(source), -1, ws)
    return ws.t_first, ws.parent


@njit(cache=True, parallel=True)
def _batch(indptr, indices, delays, elen, sources, mask, out_t, out_parent):
    n = indptr.shape[0] - 1
    for s in prange(sources.shape[0]):
        length = np.empty(n, np.float64)
        _full_wave_alloc(indptr, indices, delays, 0, elen, sources[s], mask, out_t[s], out_parent[s], length)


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
    _batch(indptr, indices, delays, elen, sources, _bucket_mask(int(delays.max()) if len(delays) else 1), out_t,
           out_parent)
    return out_t, out_parent
