"""Where a grid model's neurons sit and how their delays are stored: :class:`GridLayout`.

A model whose every synapse joins two 8-neighbouring cells of its grid is recognised by
:func:`grid_layout`, which keeps its delays in a compact array: one small integer per cell when
every neuron's in-synapses share one delay (the cost of entering the cell), else 8 per cell. Cells
are numbered in the grid padded by one ring of empty cells, so a neighbour is an offset away.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from spikenav.core.graph import NEIGHBOURS_8, WaypointGraph
from spikenav.swp._types import F64Array, I64Array, IntArray
from spikenav.swp.grid import _cells as cell_kernels
from spikenav.swp.grid import _kernels as grid_kernels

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

    Examples
    --------
    >>> from spikenav.swp.grid import GridLayout
    >>> import numpy as np
    >>> L = GridLayout.from_cell_costs(np.array([[1, 1, 1], [1, 9, 1]]))
    >>> L.n_nodes, L.full, L.cell_of(4)  # node 4 is (1, 1): padded cell (2, 2) of a 4 x 5 grid
    (6, True, 12)
    """

    shape: tuple[int, int]
    off: I64Array
    dcell: IntArray
    ddir: IntArray
    dlen: F64Array
    max_delay: int
    _cells: IntArray | None = None
    deg: IntArray = field(default_factory=lambda: np.zeros(0, np.uint8))

    def __post_init__(self) -> None:
        self._made: IntArray | None = None  # a full grid's cells, once asked for
        if len(self.dcell) and len(self.deg) != len(self.dcell):
            self.deg = cell_kernels.neighbour_counts(self.dcell, self.off, self.shape[1] + 2)

    @property
    def n_cells(self) -> int:
        """Number of cells of the padded grid, ``(rows + 2) * (cols + 2)``."""
        return (self.shape[0] + 2) * (self.shape[1] + 2)

    @property
    def full(self) -> bool:
        """Every cell of the map is a neuron (node <-> cell by arithmetic)."""
        return self._cells is None

    @property
    def n_nodes(self) -> int:
        """Number of nodes (neurons)."""
        return self.shape[0] * self.shape[1] if self._cells is None else len(self._cells)

    @property
    def cells(self) -> IntArray:
        """Per node its padded cell index (a full grid's made once, on first use)."""
        if self._cells is None:
            if self._made is None:
                self._made = self.cells_of(np.arange(self.n_nodes, dtype=np.int64))
            return self._made
        return self._cells

    def cells_of(self, nodes: IntArray) -> IntArray:
        """Padded cell indices of node ids."""
        if self._cells is not None:
            picked: IntArray = self._cells[nodes]
            return picked
        r, c = np.divmod(np.asarray(nodes, np.int64), self.shape[1])
        cells: IntArray = (r + 1) * (self.shape[1] + 2) + c + 1
        return cells

    def cell_of(self, node: int) -> int:
        """Return the padded cell index of one node."""
        if self._cells is not None:
            return int(self._cells[node])
        r, c = divmod(int(node), self.shape[1])
        return (r + 1) * (self.shape[1] + 2) + c + 1

    def nodes_of(self, cells: IntArray) -> I64Array:
        """Node ids of padded cell indices (which must hold neurons)."""
        cells = np.asarray(cells, np.int64)
        if self._cells is None:
            r, c = np.divmod(cells, self.shape[1] + 2)
            nodes: I64Array = (r - 1) * self.shape[1] + c - 1
            return nodes
        # (the query in the table's dtype: numpy would otherwise convert the whole table per call)
        return np.searchsorted(self._cells, cells.astype(self._cells.dtype)).astype(np.int64)

    @classmethod
    def from_cell_costs(cls, cost: IntArray, spacing: float | None = None) -> GridLayout:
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
        dlen = (
            np.zeros(0)
            if spacing is None
            else np.array([spacing * (np.sqrt(2.0) if a and b else 1.0) for a, b in NEIGHBOURS_8])
        )
        return cls((rows, cols), off, padded.reshape(-1), np.zeros(0, np.uint8), dlen, top)


def _small_dtype(top: int) -> type[np.integer[Any]]:
    for dt in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dt).max:
            return dt
    return np.int64


def _small(a: IntArray) -> IntArray:
    return a.astype(_small_dtype(int(a.max()) if a.size else 0))


def grid_layout(
    graph: WaypointGraph, delays: IntArray, edge_length: F64Array | bool | None = None
) -> GridLayout | None:
    """The compact layout of a grid model, or None when the graph is not one.

    A grid model: node ids in row-major cell order and every edge joins two 8-neighbouring
    cells. With ``edge_length`` (not None: the causal tie-break uses lengths) the node
    positions must also be an affine function of (row, col), within :data:`LENGTH_RTOL` of a
    step, so that every step of one direction has one length; it is computed from the
    positions (the CSR engine's per-edge lengths of the same steps differ by float rounding).

    Parameters
    ----------
    graph : spikenav.core.graph.WaypointGraph
        The model's graph (grid positions ``rowcol``, CSR ``indptr`` / ``indices``).
    delays : numpy.ndarray
        Integer delay >= 1 of each edge.
    edge_length : numpy.ndarray or bool, optional
        Not None (the edge lengths, or True): the causal tie-break uses step lengths (computed
        from the positions).

    Returns
    -------
    GridLayout or None
        None when the graph is not a grid model.

    Examples
    --------
    >>> from spikenav.swp.grid import grid_layout
    >>> import spikenav
    >>> m = spikenav.Model.grid(3, 4)
    >>> L = grid_layout(m.graph, m.costmap().delays)
    >>> L.shape, L.n_nodes
    ((3, 4), 12)
    """
    rows, cols = graph.shape or (0, 0)  # (None: an empty graph)
    n = graph.n_nodes
    if n == 0 or (rows + 2) * (cols + 2) > 2**31 - 2:
        return None
    Wp = cols + 2
    cells = padded_cells(graph, Wp)
    if cells is None:
        return None
    off = np.array([a * Wp + b for a, b in NEIGHBOURS_8], np.int64)
    delays = np.ascontiguousarray(delays, np.int64)
    n_cells = (rows + 2) * Wp
    per_cell = np.zeros(n_cells, np.int64)
    dirs = np.empty(len(delays), np.int8)
    grid, uniform = grid_kernels.scan_grid_edges(
        np.ascontiguousarray(graph.indptr, np.int64),
        np.ascontiguousarray(graph.indices, np.int64),
        cells,
        delays,
        off,
        n_cells,
        per_cell,
        dirs,
    )
    if not grid:
        return None
    dlen = np.zeros(0) if edge_length is None else _step_lengths(graph)
    if dlen is None:
        return None
    max_delay = int(delays.max()) if len(delays) else 1
    dcell: IntArray = np.zeros(0, np.uint8)
    ddir: IntArray = np.zeros(0, np.uint8)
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


def padded_cells(graph: WaypointGraph, wp: int) -> IntArray | None:
    """Each node's cell in its grid padded by one ring of empty cells, when nodes run in row-major order.

    Parameters
    ----------
    graph : WaypointGraph
        A graph whose nodes have grid positions (``graph.rowcol``).
    wp : int
        Columns of the padded grid (the grid's columns + 2).

    Returns
    -------
    numpy.ndarray or None
        ``(row + 1) * wp + col + 1`` per node, ascending; None when the cells do not ascend with
        the node ids (two nodes in one cell, or nodes out of row-major order).

    Examples
    --------
    >>> import spikenav
    >>> padded_cells(spikenav.Model.grid(2, 3).graph, 5).tolist()
    [6, 7, 8, 11, 12, 13]
    """
    rc = graph.rowcol
    cells: IntArray = (rc[:, 0] + 1) * wp + (rc[:, 1] + 1)
    return None if np.any(np.diff(cells) <= 0) else cells


def _step_lengths(graph: WaypointGraph) -> F64Array | None:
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
    resid = grid_kernels.affine_residual(np.ascontiguousarray(rc), xy, np.ascontiguousarray(coef)) if len(rc) else 0.0
    if resid > LENGTH_RTOL * unit:
        return None
    return steps
