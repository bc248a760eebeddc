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
import numpy.typing as npt
from numba import njit, prange

from spikenav.swp._queue import bucket_mask
from spikenav.swp._types import F64Array, I64Array, IntArray
from spikenav.swp.event._kernels import event_full_wave, event_plan, event_wave, event_wave_times
from spikenav.swp.event.workspace import Workspace

__all__ = ["PathQuery", "Workspace", "batch_waves", "full_wave", "query"]


def _csr(indptr: npt.ArrayLike, indices: npt.ArrayLike, delays: npt.ArrayLike) -> tuple[I64Array, I64Array, I64Array]:
    """The network as contiguous int64 arrays, checked (:func:`_check`)."""
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    delays = np.ascontiguousarray(delays, dtype=np.int64)
    _check(indptr, indices, delays)
    return indptr, indices, delays


def _check(indptr: I64Array, indices: I64Array, delays: I64Array) -> None:
    if len(delays) != len(indices):
        raise ValueError(f"one delay per edge expected ({len(indices)}), got {len(delays)}")
    if len(delays) and int(np.min(delays)) < 1:
        raise ValueError("SWP delays are integers >= 1")


def _run_wave(
    indptr: IntArray, indices: IntArray, delays: IntArray, elen: F64Array, source: int, goal: int, ws: Workspace
) -> tuple[int, int]:
    """:func:`event_wave` on ``ws``, enlarging its queue until it suffices; returns (goal_time, spikes)."""
    while True:
        goal_time, spikes, _ = event_wave(indptr, indices, delays, 0, elen, source, goal, ws.mask, *ws.arrays())
        if spikes >= 0:
            return int(goal_time), int(spikes)
        ws.grow()


def query(
    indptr: IntArray,
    indices: IntArray,
    delays: IntArray,
    elen: F64Array | None,
    source: int,
    goal: int,
    workspace: Workspace | None = None,
) -> tuple[int, int, Workspace]:
    """Run a wave from ``source`` until ``goal`` fires.

    Parameters
    ----------
    indptr, indices : numpy.ndarray
        CSR network: synapse ``k`` of neuron ``i`` (``indptr[i] <= k < indptr[i + 1]``) goes to
        ``indices[k]``.
    delays : numpy.ndarray
        Integer delay >= 1 of each synapse.
    elen : numpy.ndarray or None
        Length in metres of each synapse for the causal tie-break; None: ties go to the lowest id.
    source, goal : int
        The neuron that fires first, and the one whose spike ends the wave.
    workspace : Workspace, optional
        Work arrays to reuse (a new one when it does not fit the graph).

    Returns
    -------
    goal_time : int
        The goal's first-spike time, or -1 if it can never fire.
    spikes : int
        Neurons that fired up to and including the goal's time step.
    ws : Workspace
        ``ws.t_first`` (first-spike times, -1 = not fired) and ``ws.parent`` (causes).

    Examples
    --------
    >>> import numpy as np
    >>> from spikenav.swp.event import query
    >>> indptr, indices = np.array([0, 2, 3, 4, 4]), np.array([1, 2, 3, 3])
    >>> delays = np.array([2, 1, 1, 3])  # 0 -> 1 (2), 0 -> 2 (1), 1 -> 3 (1), 2 -> 3 (3)
    >>> goal_time, spikes, ws = query(indptr, indices, delays, None, 0, 3)
    >>> goal_time, spikes, ws.t_first.tolist()
    (3, 4, [0, 2, 1, 3])
    """
    n = len(indptr) - 1
    max_delay = int(delays.max()) if len(delays) else 1
    ws = workspace
    if elen is None:
        elen = np.zeros(0)  # no lengths: ties go to the lowest id
    if ws is None or not ws.fits(n, max_delay):
        ws = Workspace(n, len(indices), max_delay)
    goal_time, spikes = _run_wave(indptr, indices, delays, elen, int(source), int(goal), ws)
    return goal_time, spikes, ws


def _compact_delays(delays: IntArray) -> IntArray:
    top = int(delays.max()) if len(delays) else 1
    for dt in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dt).max:
            return delays.astype(dt)
    return delays


def _pack_synapses(indices: IntArray, delays: IntArray, n: int) -> tuple[IntArray, IntArray | None, int]:
    """``(syn, delays_or_None, shift)`` for the kernels: ``(target << shift) | delay`` in one
    uint32 per synapse when that fits (one array to stream per neuron instead of two), else the
    narrowest separate arrays (``shift`` unused).
    """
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
    start first, as a new array, or raises :class:`~spikenav.core.errors.NoPathError`;
    :meth:`wave` runs a full wave, :meth:`times` a full wave that records first-spike times
    only. After a call, ``workspace`` holds that wave's first-spike times (``t_first``) and
    causes (``parent``; not after :meth:`times`).

    Parameters
    ----------
    indptr, indices, delays : CSR graph and integer delays >= 1.
    elen : optional per-edge lengths (metres) for the causal tie-break; None = ties go to the
        lowest id.

    Examples
    --------
    On a 2 x 2 grid model (every delay 1 here):

    >>> import spikenav
    >>> from spikenav.swp.event import PathQuery
    >>> m = spikenav.Model.grid(2, 2)
    >>> g = m.graph
    >>> pq = PathQuery(g.indptr, g.indices, m.costmap().delays)
    >>> pq(0, 3).tolist()
    [0, 3]
    >>> pq.times(0), pq.workspace.t_first.tolist()
    (4, [0, 1, 1, 1])
    """

    __slots__ = ("indptr", "elen", "n", "workspace", "_syn", "_delays", "_shift", "_pre", "_args", "_out")

    def __init__(
        self, indptr: npt.ArrayLike, indices: npt.ArrayLike, delays: npt.ArrayLike, elen: npt.ArrayLike | None = None
    ) -> None:
        indptr, indices, delays = _csr(indptr, indices, delays)
        self.n = n = len(indptr) - 1
        self.indptr = indptr
        self._syn, self._delays, self._shift = _pack_synapses(indices, delays, n)
        self.elen = np.zeros(0) if elen is None else np.ascontiguousarray(elen, dtype=np.float64)
        if elen is not None and len(self.elen) != len(indices):
            raise ValueError(f"one edge length per edge expected ({len(indices)}), got {len(self.elen)}")
        max_delay = int(delays.max()) if len(delays) else 1
        self.workspace = Workspace(n, len(indices), max_delay)
        self._pre: tuple[IntArray, IntArray, IntArray | None, int, F64Array] = (
            self.indptr,
            self._syn,
            self._delays,
            self._shift,
            self.elen,
        )
        self._bind()

    @property
    def indices(self) -> IntArray:
        """Each synapse's target (a decoded copy when the synapses are packed)."""
        if self._delays is None:
            return (self._syn >> np.uint32(self._shift)).astype(np.int32)
        return self._syn

    @property
    def delays(self) -> IntArray:
        """Each synapse's delay (a decoded copy when the synapses are packed)."""
        if self._delays is None:
            return _compact_delays((self._syn & np.uint32((1 << self._shift) - 1)).astype(np.int64))
        return self._delays

    def _bind(self) -> None:
        ws = self.workspace
        self._out = ws.path
        self._args: tuple[int, I64Array, I64Array, F64Array, IntArray, IntArray, IntArray, I64Array] = (
            ws.mask,
            *ws.arrays(),
            ws.path,
        )

    def _grow(self) -> None:
        self.workspace.grow()
        self._bind()

    def __call__(self, source: int, goal: int) -> I64Array:
        """Return the node path ``source -> goal``, start first, as a new array.

        Raises
        ------
        ValueError
            If ``source`` or ``goal`` is not a node of the graph.
        NoPathError
            If no spike from ``source`` reaches ``goal``.
        """
        if not (0 <= source < self.n and 0 <= goal < self.n):
            raise ValueError("source/goal out of range")
        # *(...): the same bytecode as two star-args in the call, which mypy matches wrongly to the parameters
        k = event_plan(*(*self._pre, source, goal, *self._args))
        while k < 0:
            self._grow()
            k = event_plan(*(*self._pre, source, goal, *self._args))
        if k == 0:
            from spikenav.core.errors import NoPathError

            raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
        return self._out[:k].copy()

    def wave(self, source: int, goal: int = -1) -> tuple[int, int]:
        """Run a wave (full when ``goal < 0``); returns ``(goal_time, spikes)``.

        The first-spike times and causes are left in ``workspace`` (not copied).
        """
        if not 0 <= source < self.n:
            raise ValueError("source out of range")
        while True:
            goal_time, spikes, _ = event_wave(*(*self._pre, source, goal, *self._args[:-1]))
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
            spikes, _ = event_wave_times(
                self.indptr,
                self._syn,
                self._delays,
                self._shift,
                source,
                ws.mask,
                ws.t_first,
                ws.pool,
                ws.link,
                ws.tail,
            )
            if spikes >= 0:
                return int(spikes)
            self._grow()


def full_wave(
    indptr: npt.ArrayLike, indices: npt.ArrayLike, delays: npt.ArrayLike, source: int, elen: npt.ArrayLike | None = None
) -> tuple[I64Array, I64Array]:
    """Every neuron's first-spike time for a wave started at ``source`` (-1: never fires).

    Parameters
    ----------
    indptr, indices, delays : numpy.ndarray
        CSR network and integer delays >= 1 (as :func:`query`).
    source : int
        The neuron that fires first.
    elen : numpy.ndarray, optional
        Length in metres of each synapse for the causal tie-break; None: ties go to the lowest id.

    Returns
    -------
    t_first, parent : numpy.ndarray
        First-spike times, and each neuron's cause (-1: none) for the causal readout.

    Raises
    ------
    ValueError
        If there is not one delay >= 1 per synapse.

    Examples
    --------
    A chain ``0 -> 1 -> 2`` (delays 4 and 1) and a neuron 3 nothing reaches:

    >>> from spikenav.swp.event import full_wave
    >>> t_first, parent = full_wave([0, 1, 2, 2, 2], [1, 2], [4, 1], 0)
    >>> t_first.tolist(), parent.tolist()
    ([0, 4, 5, -1], [-1, 0, 1, -1])
    """
    indptr, indices, delays = _csr(indptr, indices, delays)
    if elen is None:
        elen = np.zeros(0)  # no lengths: ties go to the lowest id, as with all-zero lengths
    n = len(indptr) - 1
    ws = Workspace(n, len(indices), int(delays.max()) if len(delays) else 1)
    _run_wave(indptr, indices, delays, np.ascontiguousarray(elen, np.float64), int(source), -1, ws)
    return ws.t_first, ws.parent


@njit(cache=True, parallel=True)
def _batch(
    indptr: I64Array,
    indices: I64Array,
    delays: I64Array,
    elen: F64Array,
    sources: I64Array,
    mask: int,
    out_t: I64Array,
    out_parent: I64Array,
) -> None:
    n = indptr.shape[0] - 1
    for s in prange(sources.shape[0]):
        length = np.empty(n, np.float64)
        event_full_wave(indptr, indices, delays, 0, elen, sources[s], mask, out_t[s], out_parent[s], length)


def batch_waves(
    indptr: npt.ArrayLike,
    indices: npt.ArrayLike,
    delays: npt.ArrayLike,
    sources: npt.ArrayLike,
    elen: npt.ArrayLike | None = None,
) -> tuple[I64Array, I64Array]:
    """Full waves from each of ``sources`` (parallel over sources).

    Parameters
    ----------
    indptr, indices, delays : numpy.ndarray
        CSR network and integer delays >= 1 (as :func:`query`).
    sources : array_like of int
        The neuron that fires first in each wave.
    elen : numpy.ndarray, optional
        Length in metres of each synapse for the causal tie-break; None: ties go to the lowest id.

    Returns
    -------
    t_first, parent : numpy.ndarray
        Both ``(len(sources), n)``: row ``k`` is :func:`full_wave` from ``sources[k]``.

    Raises
    ------
    ValueError
        As :func:`full_wave`.

    Examples
    --------
    Two neurons joined both ways (delays 2 and 3), a wave from each:

    >>> from spikenav.swp.event import batch_waves
    >>> t_first, parent = batch_waves([0, 1, 2], [1, 0], [2, 3], [0, 1])
    >>> t_first.tolist(), parent.tolist()
    ([[0, 2], [3, 0]], [[-1, 0], [1, -1]])
    """
    indptr, indices, delays = _csr(indptr, indices, delays)
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    n = len(indptr) - 1
    elen = np.zeros(0) if elen is None else np.ascontiguousarray(elen, np.float64)
    out_t = np.empty((len(sources), n), np.int64)
    out_parent = np.empty((len(sources), n), np.int64)
    _batch(
        indptr, indices, delays, elen, sources, bucket_mask(int(delays.max()) if len(delays) else 1), out_t, out_parent
    )
    return out_t, out_parent
