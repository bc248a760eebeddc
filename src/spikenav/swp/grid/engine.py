"""The grid-native SWP engine: :class:`GridQuery`, used automatically for grid models.

A model whose every synapse joins two 8-neighbouring cells of its grid (a map imported from an
image, :meth:`spikenav.model.Model.grid`) needs no CSR for its wave: :func:`grid_layout`
recognises it and keeps the delays in a compact array (one small integer per cell when every
neuron's in-synapses share one delay, else 8 per cell). :class:`GridQuery` answers the same
calls as :class:`~spikenav.swp.event.engine.PathQuery` (``pq(s, g)``, :meth:`~GridQuery.wave`,
:meth:`~GridQuery.times`) with the same first-spike times, causes and paths, in node ids.

Per-cell delays run on :mod:`spikenav.swp.grid._cells` (each neuron queued once, causes read
afterwards for the goal's tight ancestors only); per-direction delays on the block-queue wave of
:mod:`spikenav.swp.grid._kernels`. A full grid (every cell a neuron, as
:meth:`GridLayout.from_cell_costs` makes) stores no node <-> cell tables: they are arithmetic.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from spikenav.core.graph import WaypointGraph
from spikenav.swp._queue import BLOCK_LOG, UNREACHED, bucket_mask, queue_blocks
from spikenav.swp._trace import follow_dirs
from spikenav.swp._types import F64Array, I64Array, IntArray
from spikenav.swp.grid import _cells as cell_kernels
from spikenav.swp.grid import _kernels as grid_kernels
from spikenav.swp.grid.layout import GridLayout, grid_layout

#: Grid models of at least this many nodes plan on the grid engine by default (``engine="event"``).
#: Below it the CSR engine's single compiled call has less per-call overhead (a few microseconds)
#: and the wave is too short for the grid's savings to matter.
GRID_ENGINE_MIN_NODES = 4096

_NO_TIMES = np.zeros(0, np.int64)  # cplan's ``times`` when per-node times are not asked for

# The kernels' arguments before and after (source, goal), bound once per layout (:meth:`GridQuery._bind`).
_CellPre = tuple[IntArray, IntArray, IntArray, F64Array, IntArray, IntArray, int]
_CellPost = tuple[int, IntArray, IntArray, I64Array, IntArray, F64Array, IntArray, I64Array]
_GridPre = tuple[IntArray, IntArray, IntArray, F64Array, IntArray, IntArray]
_GridState = tuple[int, np.signedinteger[Any], IntArray, IntArray, F64Array, IntArray, I64Array, I64Array, I64Array]
_GridPost = tuple[
    int, np.signedinteger[Any], IntArray, IntArray, F64Array, IntArray, I64Array, I64Array, I64Array, I64Array
]


class GridQuery:
    """Repeated SWP queries on one grid model, on the grid engine (drop-in for ``PathQuery``).

    ``gq(source, goal)`` returns the node path (start first) or raises
    :class:`~spikenav.core.errors.NoPathError`; :meth:`wave` and :meth:`times` run a wave and leave
    the per-cell results in place (:meth:`first_spike` gives them per node, :meth:`trace` the
    causal path, :meth:`parents` every cause).

    Parameters
    ----------
    layout : GridLayout
        The grid model's neurons and delays (:func:`~spikenav.swp.grid.layout.grid_layout`).

    Examples
    --------
    >>> from spikenav.swp.grid import GridLayout, GridQuery
    >>> import numpy as np
    >>> gq = GridQuery(GridLayout.from_cell_costs(np.array([[1, 1, 1], [1, 9, 1]])))
    >>> gq(0, 5).tolist()  # around the dear cell (1, 1)
    [0, 1, 5]
    >>> gq.times(0) and gq.first_spike().tolist()
    [0, 1, 2, 1, 9, 2]
    """

    def __init__(self, layout: GridLayout):
        self.layout = L = layout
        self.n = L.n_nodes
        self.per_cell = len(L.dcell) > 0
        self.mask = bucket_mask(L.max_delay)
        nc = L.n_cells
        big = (self.n + 1) * max(L.max_delay, 1) >= 2**31 - 2
        self._tdt: type[np.signedinteger[Any]] = np.int64 if big else np.int32
        self._unreached: np.signedinteger[Any] = np.int64(UNREACHED) if big else np.int32(2**31 - 1)
        self.t_first: IntArray = np.full(nc, -1, self._tdt)
        self.pdir: IntArray = np.full(nc, grid_kernels.NO_DIR, np.uint8)
        self.length: F64Array = np.empty(nc if len(L.dlen) else 1, np.float64)  # written only where causes are set
        self.path: I64Array = np.empty(max(self.n, 1), np.int64)
        idt = np.int32 if nc < 2**31 - 1 else np.int64
        self.nxt: IntArray = np.empty(nc if self.per_cell else 0, idt)  # per-cell wave: bucket lists, goal ancestors
        self.buf: IntArray = np.empty(nc if self.per_cell else 0, idt)
        self.head: I64Array = np.empty(self.mask + 1, np.int64)
        self._node_of: IntArray | None = None
        self._cells_arg = np.zeros(0, np.int32) if L.full else L.cells
        self.last: tuple[int, int, int, int] | None = None  # (source cell, goal_time, spikes, events) of the last wave
        self._last_goal = -1
        self._causes = False  # the last wave set every neuron's cause (block-queue wave)
        # block queue, empty until first needed
        self.pool: IntArray = np.zeros(0, np.int32)
        self.link: I64Array = np.zeros(0, np.int64)
        self.tail: I64Array = np.zeros(0, np.int64)
        self.ring: I64Array = np.zeros(0, np.int64)
        # bound by _bind: the per-cell kernels' arguments, or the block-queue kernels'
        self._cell_pre: _CellPre
        self._cell_post: _CellPost
        self._grid_pre: _GridPre
        self._grid_post: _GridPost
        if not self.per_cell:
            self._make_queue()
        self._bind()

    @property
    def node_of(self) -> IntArray:
        """Node id of every padded cell (-1: no neuron), made on first use."""
        if self._node_of is None:
            L = self.layout
            node_of: IntArray = np.full(L.n_cells, -1, np.int32 if self.n < 2**31 - 1 else np.int64)
            node_of[L.cells] = np.arange(self.n)
            self._node_of = node_of
        return self._node_of

    def _make_queue(self, nblocks: int | None = None) -> None:
        mask = self.mask
        self.tail = np.empty(mask + 1, np.int64)
        self.ring = np.empty(mask + 1, np.int64)
        self.link = np.empty(nblocks or queue_blocks(self.n, mask), np.int64)
        self.pool = np.empty(len(self.link) << BLOCK_LOG, np.int32)

    def _bind(self) -> None:
        L = self.layout
        if self.per_cell:
            node_of = np.zeros(0, np.int32) if L.full else self.node_of
            self._cell_pre = (L.dcell, L.deg, L.off, L.dlen, self._cells_arg, node_of, L.shape[1])
            self._cell_post = (
                self.mask,
                self.t_first,
                self.nxt,
                self.head,
                self.pdir,
                self.length,
                self.buf,
                self.path,
            )
        else:
            self._grid_pre = (L.dcell, L.ddir, L.off, L.dlen, L.cells, self.node_of)
            self._grid_post = (*self._gwave_state(), self.path)

    def _gwave_state(self) -> _GridState:
        """The block-queue kernels' arguments from the bucket mask on: results and queue, as bound now."""
        return (
            self.mask,
            self._unreached,
            self.t_first,
            self.pdir,
            self.length,
            self.pool,
            self.link,
            self.tail,
            self.ring,
        )

    def delays_changed(self) -> None:
        """Re-size the bucket queue after ``layout``'s delays were changed in place (replanning)."""
        L = self.layout
        mask = bucket_mask(L.max_delay)
        if (self.n + 1) * max(L.max_delay, 1) >= 2**31 - 2 and self._tdt != np.int64:
            self._tdt, self._unreached = np.int64, np.int64(UNREACHED)
            self.t_first = self.t_first.astype(np.int64)
        if mask != self.mask:
            self.mask = mask
            self.head = np.empty(mask + 1, np.int64)
            if len(self.link):
                self._make_queue()
        self._bind()

    def _grow(self) -> None:
        self._make_queue(2 * len(self.link))
        self._bind()

    @classmethod
    def from_graph(
        cls, graph: WaypointGraph, delays: IntArray, edge_length: F64Array | bool | None = None
    ) -> GridQuery | None:
        """A query object for ``graph`` with per-edge ``delays``, or None if it is not a grid model."""
        layout = grid_layout(graph, delays, edge_length)
        return None if layout is None else cls(layout)

    def _check(self, node: int) -> int:
        if not 0 <= node < self.n:
            raise ValueError("source/goal out of range")
        return self.layout.cell_of(node)

    def _run(self, source_cell: int, goal_cell: int, causes: bool, out: I64Array | None = None) -> tuple[int, int, int]:
        L = self.layout
        self._last_goal = goal_cell
        if self.per_cell and not causes:
            gt, spikes, events, _ = cell_kernels.cwave(
                L.dcell, L.deg, L.off, source_cell, goal_cell, self.mask, self.t_first, self.nxt, self.head
            )
            self._causes = False
            self.last = (source_cell, int(gt), int(spikes), int(events))
            if out is not None:
                self._times(out)
            return int(gt), int(spikes), int(events)
        if not len(self.link):
            self._make_queue()
        while True:
            gt, spikes, events = grid_kernels.gwave(
                L.dcell, L.ddir, L.off, L.dlen, L.cells, source_cell, goal_cell, *self._gwave_state(), causes
            )
            if spikes >= 0:
                self._causes = bool(causes)
                self.last = (source_cell, int(gt), int(spikes), int(events))
                if out is not None:
                    self._times(out)
                return int(gt), int(spikes), int(events)
            self._grow()

    def wave(self, source: int, goal: int = -1, out: I64Array | None = None) -> tuple[int, int]:
        """Run a wave (full when ``goal < 0``); returns ``(goal_time, spikes)`` like ``PathQuery.wave``.

        Causes are then read by :meth:`trace` (the goal's ancestors only) or :meth:`parents`.
        ``out`` (an int64 array of one entry per node), if given, receives :meth:`first_spike`
        (without a new array).
        """
        s = self._check(source)
        g = -1 if goal < 0 else self._check(goal)
        if out is not None and (out.shape != (self.n,) or out.dtype != np.int64):
            raise ValueError("out must be an int64 array with one entry per node")
        gt, spikes, _ = self._run(s, g, not self.per_cell, out)
        return gt, spikes

    def times(self, source: int) -> int:
        """Full wave recording first-spike times only; returns the spike count."""
        return self._run(self._check(source), -1, False)[1]

    @property
    def events(self) -> int:
        """Synaptic events of the last wave (deliveries up to the goal's step; all for a full wave)."""
        return self.last[3] if self.last else 0

    def first_spike(self) -> I64Array:
        """The last wave's first-spike time of every node (-1: did not fire), a new int64 array."""
        return self._times(np.empty(self.n, np.int64))

    def _times(self, out: I64Array) -> I64Array:
        L = self.layout
        if L.full:
            cell_kernels.full_times(self.t_first, L.shape[0], L.shape[1], out)
        else:
            grid_kernels.gather_times(self.t_first, L.cells, out)
        return out

    def trace(self, source: int, goal: int) -> I64Array:
        """Node path from the last wave's causes (the goal must have fired)."""
        L = self.layout
        s, g = L.cell_of(source), L.cell_of(goal)
        if not self._causes:
            if self.t_first[g] < 0:
                raise ValueError("the goal did not fire in the last wave")
            cell_kernels.goal_causes(
                L.dcell,
                L.off,
                L.dlen,
                self.t_first,
                s,
                g,
                self.mask,
                self.nxt,
                self.head,
                self.pdir,
                self.length,
                self.buf,
            )
        k = follow_dirs(self.pdir, L.off, s, g, self.path)
        return L.nodes_of(self.path[:k])

    def parents(self) -> I64Array:
        """The last wave's cause of every node (-1: none), a new array."""
        L = self.layout
        if not self._causes and self.last is not None:  # times-only wave: run it again with every cause
            self._run(self.last[0], self._last_goal, True)
        cells = L.cells
        pd = self.pdir[cells]
        out = np.full(self.n, -1, np.int64)
        ok = pd != grid_kernels.NO_DIR
        out[ok] = L.nodes_of(cells[ok] - L.off[pd[ok]])
        return out

    def __call__(self, source: int, goal: int, times: I64Array | None = None) -> I64Array:
        """The causal node path ``source -> goal`` (one compiled call: wave until the goal fires + trace).

        ``times`` (an int64 array of one entry per node), if given, receives the wave's
        :meth:`first_spike`. Raises :class:`~spikenav.core.errors.NoPathError` when the goal never fires.
        """
        if not (0 <= source < self.n and 0 <= goal < self.n):
            raise ValueError("source/goal out of range")
        if times is not None and (times.shape != (self.n,) or times.dtype != np.int64):
            raise ValueError("times must be an int64 array with one entry per node")
        if self.per_cell:
            # *(...): the same bytecode as two star-args in the call, which mypy matches wrongly to the parameters
            k, gt, spikes, events = cell_kernels.cplan(
                *(*self._cell_pre, source, goal, *self._cell_post, _NO_TIMES if times is None else times)
            )
            self._causes = False
        else:
            k, gt, spikes, events = grid_kernels.gplan(*(*self._grid_pre, source, goal, *self._grid_post))
            while k < 0:
                self._grow()
                k, gt, spikes, events = grid_kernels.gplan(*(*self._grid_pre, source, goal, *self._grid_post))
            self._causes = True
            if times is not None:
                self._times(times)
        self.last = (self.layout.cell_of(source), int(gt), int(spikes), int(events))
        self._last_goal = self.layout.cell_of(goal)
        if k == 0:
            from spikenav.core.errors import NoPathError

            raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
        return self.path[:k].copy()
