"""The grid-native SWP engine: :class:`GridQuery`, used automatically for grid models.

A model whose every synapse joins two 8-neighbouring cells of its grid (a map imported from an
image, :meth:`spikenav.model.Model.grid`) needs no CSR for its wave: :func:`grid_layout`
recognises it and keeps the delays in a compact array (one small integer per cell when every
neuron's in-synapses share one delay, else 8 per cell). :class:`GridQuery` answers the same
calls as :class:`~spikenav.swp.engine.PathQuery` (``pq(s, g)``, :meth:`~GridQuery.wave`,
:meth:`~GridQuery.times`) with the same first-spike times, causes and paths, in node ids.

Per-cell delays run on :mod:`spikenav.swp.cell_kernels` (each neuron queued once, causes read
afterwards for the goal's tight ancestors only); per-direction delays on the block-queue wave of
:mod:`spikenav.swp.grid_kernels`. A full grid (every cell a neuron, as
:meth:`GridLayout.from_cell_costs` makes) stores no node <-> cell tables: they are arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spikenav.core.graph import NEIGHBOURS_8
from spikenav.swp import cell_kernels as C
from spikenav.swp import grid_kernels as K
from spikenav.swp.bucket_queue import _BLOCK_LOG, _UNREACHED, _bucket_mask, _queue_blocks

#: Grid models of at least this many nodes plan on the grid engine by default (``engine="event"``).
#: Below it the CSR engine's single compiled call has less per-call overhead (a few microseconds)
#: and the wave is too short for the grid's savings to matter.
GRID_ENGINE_MIN_NODES = 4096

_NO_TIMES = np.zeros(0, np.int64)  # cplan's ``times`` when per-node times are not asked for

#: Largest deviation of a node from the affine grid of its (row, col), relative to a step, for the
#: grid engine (beyond it the CSR engine, whose tie-break uses each edge's own length, is kept).
LENGTH_RTOL = 1e-6


@dataclass
class GridLayout:
    """Where the neurons of a grid model sit and how their synapses are stored.

    Attributes
    ----------
    shape : (rows, cols) of the map; cells are numbered in the grid padded by one ring.
    off : 8 int offsets of the neighbours (:data:`~spikenav.core.graph.NEIGHBOURS_8` order).
    dcell : per padded cell delay of entering it (0: no neuron), or empty.
    ddir : per padded cell and direction delay (0: no synapse), or empty (when ``dcell`` is used).
    dlen : 8 step lengths in metres, or empty (no lengths).
    cells : int array, per node: its padded cell index (ascending, so node order = cell order);
        made on first use for a full grid (node ``r * cols + c`` at cell ``(r + 1, c + 1)``).
    deg : per padded cell, the number of neurons among its 8 neighbours (per-cell delays only).
    """

    shape: tuple[int, int]
    off: np.ndarray
    dcell: np.ndarray
    ddir: np.ndarray
    dlen: np.ndarray
    max_delay: int
    _cells: np.ndarray | None = None
    deg: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))

    def __post_init__(self):
        self._made = None  # a full grid's cells, once asked for
        if len(self.dcell) and len(self.deg) != len(self.dcell):
            self.deg = C.neighbour_counts(self.dcell, self.off, self.shape[1] + 2)

    @property
    def n_cells(self) -> int:
        return (self.shape[0] + 2) * (self.shape[1] + 2)

    @property
    def full(self) -> bool:
        """Every cell of the map is a neuron (node <-> cell by arithmetic)."""
        return self._cells is None

    @property
    def n_nodes(self) -> int:
        return self.shape[0] * self.shape[1] if self._cells is None else len(self._cells)

    @property
    def cells(self) -> np.ndarray:
        if self._cells is None:
            if self._made is None:
                self._made = self.cells_of(np.arange(self.n_nodes, dtype=np.int64))
            return self._made
        return self._cells

    def cells_of(self, nodes: np.ndarray) -> np.ndarray:
        """Padded cell indices of node ids."""
        if self._cells is not None:
            return self._cells[nodes]
        r, c = np.divmod(np.asarray(nodes, np.int64), self.shape[1])
        return (r + 1) * (self.shape[1] + 2) + c + 1

    def cell_of(self, node: int) -> int:
        if self._cells is not None:
            return int(self._cells[node])
        r, c = divmod(int(node), self.shape[1])
        return (r + 1) * (self.shape[1] + 2) + c + 1

    def nodes_of(self, cells: np.ndarray) -> np.ndarray:
        """Node ids of padded cell indices (which must hold neurons)."""
        cells = np.asarray(cells, np.int64)
        if self._cells is None:
            r, c = np.divmod(cells, self.shape[1] + 2)
            return (r - 1) * self.shape[1] + c - 1
        # (the query in the table's dtype: numpy would otherwise convert the whole table per call)
        return np.searchsorted(self._cells, cells.astype(self._cells.dtype)).astype(np.int64)

    @classmethod
    def from_cell_costs(cls, cost: np.ndarray, spacing: float | None = None) -> GridLayout:
        """The layout of a full ``rows x cols`` grid whose delay of entering cell ``(r, c)`` is
        ``cost[r, c]`` (integers >= 1), built without any CSR; node ``r * cols + c``.
        ``spacing``: step length (diagonals ``sqrt(2)`` times) for the causal tie-break, None = none.
        """
        cost = np.asarray(cost)
        rows, cols = cost.shape
        if cost.size == 0 or int(cost.min()) < 1:
            raise ValueError("cell costs are integer delays >= 1")
        top = int(cost.max())
        Wp = cols + 2
        padded = np.zeros((rows + 2, Wp), _small_dtype(top))
        padded[1:-1, 1:-1] = cost
        off = np.array([a * Wp + b for a, b in NEIGHBOURS_8], np.int64)
        dlen = np.zeros(0) if spacing is None else np.array(
            [spacing * (np.sqrt(2.0) if a and b else 1.0) for a, b in NEIGHBOURS_8])
        return cls((rows, cols), off, padded.reshape(-1), np.zeros(0, np.uint8), dlen, top)


def _small_dtype(top: int):
    for dt in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dt).max:
            return dt
    return np.int64


def _small(a: np.ndarray) -> np.ndarray:
    return a.astype(_small_dtype(int(a.max()) if a.size else 0))


def grid_layout(graph, delays, edge_length=None) -> GridLayout | None:
    """The compact layout of a grid model, or None when the graph is not one.

    A grid model: node ids in row-major cell order and every edge joins two 8-neighbouring
    cells. With ``edge_length`` (not None: the causal tie-break uses lengths) the node
    positions must also be an affine function of (row, col), within :data:`LENGTH_RTOL` of a
    step, so that every step of one direction has one length; it is computed from the
    positions (the CSR engine's per-edge lengths of the same steps differ by float rounding).
    """
    rows, cols = graph.shape
    rc = graph.rowcol
    n = graph.n_nodes
    if n == 0 or (rows + 2) * (cols + 2) > 2**31 - 2:
        return None
    Wp = cols + 2
    cells = (rc[:, 0] + 1) * Wp + (rc[:, 1] + 1)
    if n > 1 and np.any(np.diff(cells) <= 0):
        return None
    off = np.array([a * Wp + b for a, b in NEIGHBOURS_8], np.int64)
    delays = np.ascontiguousarray(delays, np.int64)
    n_cells = (rows + 2) * Wp
    per_cell = np.zeros(n_cells, np.int64)
    dirs = np.empty(len(delays), np.int8)
    grid, uniform = K.scan_grid_edges(np.ascontiguousarray(graph.indptr, np.int64),
                                      np.ascontiguousarray(graph.indices, np.int64), cells, delays, off, n_cells,
                                      per_cell, dirs)
    if not grid:
        return None
    dlen = np.zeros(0)
    if edge_length is not None:
        dlen = _step_lengths(graph)
        if dlen is None:
            return None
    max_delay = int(delays.max()) if len(delays) else 1
    dcell = np.zeros(0, np.uint8)
    ddir = np.zeros(0, np.uint8)
    if uniform:
        per_cell[cells] = np.maximum(per_cell[cells], 1)  # isolated neurons: never entered
        dcell = _small(per_cell)
    else:
        del per_cell
        full = np.zeros(8 * n_cells, np.int64)
        full[8 * np.repeat(cells, np.diff(graph.indptr)) + dirs] = delays
        ddir = _small(full)
    whole = n == rows * cols  # every cell a neuron: no tables needed
    table = None if whole else cells.astype(np.int32)  # fewer than 2**31 cells (checked above)
    return GridLayout((rows, cols), off, dcell, ddir, dlen, max_delay, table)


def _step_lengths(graph) -> np.ndarray | None:
    """Length of a step in each of the 8 directions when ``xy`` is affine in (row, col), else None."""
    rc = graph.rowcol
    xy = np.ascontiguousarray(graph.xy, np.float64)
    X = np.ones((len(rc), 3))
    X[:, :2] = rc
    coef, *_ = np.linalg.lstsq(X, xy, rcond=None)  # xy ~ r * coef[0] + c * coef[1] + coef[2]
    del X
    steps = np.array([np.hypot(*(a * coef[0] + b * coef[1])) for a, b in NEIGHBOURS_8])
    unit = max(float(np.hypot(*coef[0])), float(np.hypot(*coef[1])))
    if len(rc) > 1 and unit <= 0:
        return None
    resid = K.affine_residual(np.ascontiguousarray(rc), xy, np.ascontiguousarray(coef)) if len(rc) else 0.0
    if resid > LENGTH_RTOL * unit:
        return None
    return steps


class GridQuery:
    """Repeated SWP queries on one grid model, on the grid engine (drop-in for ``PathQuery``).

    ``gq(source, goal)`` returns the node path (start first) or raises
    :class:`~spikenav.core.errors.NoPathError`; :meth:`wave` and :meth:`times` run a wave and leave
    the per-cell results in place (:meth:`first_spike` gives them per node, :meth:`trace` the
    causal path, :meth:`parents` every cause).
    """

    def __init__(self, layout: GridLayout):
        self.layout = L = layout
        self.n = L.n_nodes
        self.per_cell = len(L.dcell) > 0
        self.mask = _bucket_mask(L.max_delay)
        nc = L.n_cells
        big = (self.n + 1) * max(L.max_delay, 1) >= 2**31 - 2
        self._tdt = np.int64 if big else np.int32
        self._unreached = np.int64(_UNREACHED) if big else np.int32(2**31 - 1)
        self.t_first = np.full(nc, -1, self._tdt)
        self.pdir = np.full(nc, K.NO_DIR, np.uint8)
        self.length = np.empty(nc if len(L.dlen) else 1, np.float64)  # written only where causes are set
        self.path = np.empty(max(self.n, 1), np.int64)
        idt = np.int32 if nc < 2**31 - 1 else np.int64
        self.nxt = np.empty(nc if self.per_cell else 0, idt)  # per-cell wave: bucket lists, goal ancestors
        self.buf = np.empty(nc if self.per_cell else 0, idt)
        self.head = np.empty(self.mask + 1, np.int64)
        self._node_of = None
        self._cells_arg = np.zeros(0, np.int32) if L.full else L.cells
        self.last = None  # (source cell, goal_time, spikes, events) of the last wave
        self._last_goal = -1
        self._causes = False  # the last wave set every neuron's cause (block-queue wave)
        self.pool = self.link = self.tail = self.ring = None  # block queue, made when first needed
        if not self.per_cell:
            self._make_queue()
        self._bind()

    @property
    def node_of(self) -> np.ndarray:
        """Node id of every padded cell (-1: no neuron), made on first use."""
        if self._node_of is None:
            L = self.layout
            self._node_of = np.full(L.n_cells, -1, np.int32 if self.n < 2**31 - 1 else np.int64)
            self._node_of[L.cells] = np.arange(self.n)
        return self._node_of

    def _make_queue(self, nblocks: int | None = None) -> None:
        mask = self.mask
        self.tail = np.empty(mask + 1, np.int64)
        self.ring = np.empty(mask + 1, np.int64)
        self.link = np.empty(nblocks or _queue_blocks(self.n, mask), np.int64)
        self.pool = np.empty(len(self.link) << _BLOCK_LOG, np.int32)

    def _bind(self) -> None:
        L = self.layout
        if self.per_cell:
            node_of = np.zeros(0, np.int32) if L.full else self.node_of
            self._pre = (L.dcell, L.deg, L.off, L.dlen, self._cells_arg, node_of, L.shape[1])
            self._post = (self.mask, self.t_first, self.nxt, self.head, self.pdir, self.length, self.buf, self.path)
        else:
            self._pre = (L.dcell, L.ddir, L.off, L.dlen, L.cells, self.node_of)
            self._post = (self.mask, self._unreached, self.t_first, self.pdir, self.length, self.pool, self.link,
                          self.tail, self.ring, self.path)

    def delays_changed(self) -> None:
        """Re-size the bucket queue after ``layout``'s delays were changed in place (replanning)."""
        L = self.layout
        mask = _bucket_mask(L.max_delay)
        if (self.n + 1) * max(L.max_delay, 1) >= 2**31 - 2 and self._tdt != np.int64:
            self._tdt, self._unreached = np.int64, np.int64(_UNREACHED)
            self.t_first = self.t_first.astype(np.int64)
        if mask != self.mask:
            self.mask = mask
            self.head = np.empty(mask + 1, np.int64)
            if self.pool is not None:
                self._make_queue()
        self._bind()

    def _grow(self) -> None:
        self._make_queue(2 * len(self.link))
        self._bind()

    @classmethod
    def from_graph(cls, graph, delays, edge_length=None) -> GridQuery | None:
        """A query object for ``graph`` with per-edge ``delays``, or None if it is not a grid model."""
        layout = grid_layout(graph, delays, edge_length)
        return None if layout is None else cls(layout)

    def _check(self, node: int) -> int:
        if not 0 <= node < self.n:
            raise ValueError("source/goal out of range")
        return self.layout.cell_of(node)

    def _run(self, source_cell: int, goal_cell: int, causes: bool, out=None) -> tuple[int, int, int]:
        L = self.layout
        self._last_goal = goal_cell
        if self.per_cell and not causes:
            gt, spikes, events, _ = C.cwave(L.dcell, L.deg, L.off, source_cell, goal_cell, self.mask, self.t_first,
                                            self.nxt, self.head)
            self._causes = False
            self.last = (source_cell, int(gt), int(spikes), int(events))
            if out is not None:
                self._times(out)
            return int(gt), int(spikes), int(events)
        if self.pool is None:
            self._make_queue()
        while True:
            gt, spikes, events = K.gwave(L.dcell, L.ddir, L.off, L.dlen, L.cells, source_cell, goal_cell, self.mask,
                                        self._unreached, self.t_first, self.pdir, self.length, self.pool, self.link,
                                        self.tail, self.ring, causes)
            if spikes >= 0:
                self._causes = bool(causes)
                self.last = (source_cell, int(gt), int(spikes), int(events))
                if out is not None:
                    self._times(out)
                return int(gt), int(spikes), int(events)
            self._grow()

    def wave(self, source: int, goal: int = -1, out: np.ndarray | None = None) -> tuple[int, int]:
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

    def first_spike(self) -> np.ndarray:
        """The last wave's first-spike time of every node (-1: did not fire), a new int64 array."""
        return self._times(np.empty(self.n, np.int64))

    def _times(self, out: np.ndarray) -> np.ndarray:
        L = self.layout
        if L.full:
            C.full_times(self.t_first, L.shape[0], L.shape[1], out)
        else:
            K.gather_times(self.t_first, L.cells, out)
        return out

    def trace(self, source: int, goal: int) -> np.ndarray:
        """Node path from the last wave's causes (the goal must have fired)."""
        L = self.layout
        s, g = L.cell_of(source), L.cell_of(goal)
        if not self._causes:
            if self.t_first[g] < 0:
                raise ValueError("the goal did not fire in the last wave")
            C.goal_causes(L.dcell, L.off, L.dlen, self.t_first, s, g, self.mask, self.nxt, self.head, self.pdir,
                          self.length, self.buf)
        k = K.gtrace(self.pdir, L.off, s, g, self.path)
        return L.nodes_of(self.path[:k])

    def parents(self) -> np.ndarray:
        """The last wave's cause of every node (-1: none), a new array."""
        L = self.layout
        if not self._causes and self.last is not None:  # times-only wave: run it again with every cause
            self._run(self.last[0], self._last_goal, True)
        cells = L.cells
        pd = self.pdir[cells]
        out = np.full(self.n, -1, np.int64)
        ok = pd != K.NO_DIR
        out[ok] = L.nodes_of(cells[ok] - L.off[pd[ok]])
        return out

    def __call__(self, source: int, goal: int, times: np.ndarray | None = None) -> np.ndarray:
        """The causal node path ``source -> goal`` (one compiled call: wave until the goal fires + trace).

        ``times`` (an int64 array of one entry per node), if given, receives the wave's
        :meth:`first_spike`. Raises :class:`~spikenav.core.errors.NoPathError` when the goal never fires.
        """
        if not (0 <= source < self.n and 0 <= goal < self.n):
            raise ValueError("source/goal out of range")
        if times is not None and (times.shape != (self.n,) or times.dtype != np.int64):
            raise ValueError("times must be an int64 array with one entry per node")
        if self.per_cell:
            k, gt, spikes, events = C.cplan(*self._pre, source, goal, *self._post,
                                            _NO_TIMES if times is None else times)
            self._causes = False
        else:
            k, gt, spikes, events = K.gplan(*self._pre, source, goal, *self._post)
            while k < 0:
                self._grow()
                k, gt, spikes, events = K.gplan(*self._pre, source, goal, *self._post)
            self._causes = True
            if times is not None:
                self._times(times)
        self.last = (self.layout.cell_of(source), int(gt), int(spikes), int(events))
        self._last_goal = self.layout.cell_of(goal)
        if k == 0:
            from spikenav.core.errors import NoPathError

            raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
        return self.path[:k].copy()
