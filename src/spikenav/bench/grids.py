"""Generated benchmark problems: 8-connected cost grids as CSR graphs.

Every cell ``(r, c)`` of a ``rows x cols`` grid is one node (id ``r * cols + c``), connected to
its 8 neighbours. A grid carries one integer *cell cost* in ``1..max_cost`` per cell and the
delay of an edge ``a -> b`` is the cost of the target cell ``b`` (the cost of entering it).
That is exactly the problem pyastar2d (``allow_diagonal=True``: a move costs the weight of the
cell entered, diagonals not scaled) and scikit-image ``MCP(fully_connected=True)`` solve (MCP
also counts the start cell's own cost, so its cumulative costs are ours plus ``cost[start]``).

Neighbours are listed in ascending id order, as :class:`~spikenav.core.graph.WaypointGraph` does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_OFFSETS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


@dataclass
class CostGrid:
    """An 8-connected cost grid as CSR arrays; per edge the target cell's cost as delay, and its length."""

    cost: np.ndarray  # (rows, cols) int64 cell costs
    indptr: np.ndarray
    indices: np.ndarray
    delays: np.ndarray  # per edge: cost of the target cell
    elen: np.ndarray  # per edge: 1 (cardinal) or sqrt(2) (diagonal), in cells

    @property
    def shape(self) -> tuple[int, int]:
        """The grid's ``(rows, cols)``."""
        return self.cost.shape

    @property
    def n_nodes(self) -> int:
        """Number of cells (one node each)."""
        return self.cost.size

    @property
    def n_edges(self) -> int:
        """Number of directed edges."""
        return len(self.indices)

    def node(self, r: int, c: int) -> int:
        """Return the node id of cell ``(r, c)`` (row-major)."""
        return int(r) * self.cost.shape[1] + int(c)

    def csr_matrix(self):
        """Return the edge delays as a scipy ``csr_matrix`` of shape ``(n_nodes, n_nodes)``."""
        from scipy.sparse import csr_matrix

        n = self.n_nodes
        return csr_matrix((self.delays.astype(np.float64), self.indices, self.indptr), shape=(n, n))


def grid_csr(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSR adjacency of the 8-connected ``rows x cols`` grid; also returns the per-edge diagonal flag."""
    n = rows * cols
    rr, cc = np.divmod(np.arange(n, dtype=np.int64), cols)
    ok = np.empty((n, 8), dtype=bool)
    tgt = np.empty((n, 8), dtype=np.int64)
    diag = np.empty((n, 8), dtype=bool)
    for k, (dr, dc) in enumerate(_OFFSETS):
        r2, c2 = rr + dr, cc + dc
        ok[:, k] = (r2 >= 0) & (r2 < rows) & (c2 >= 0) & (c2 < cols)
        tgt[:, k] = r2 * cols + c2
        diag[:, k] = dr != 0 and dc != 0
    counts = ok.sum(axis=1)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    return indptr, tgt[ok], diag[ok]


def cost_grid(rows: int, cols: int, max_cost: int = 10, seed: int = 0) -> CostGrid:
    """A grid with random integer cell costs ``1..max_cost``."""
    rng = np.random.default_rng(seed)
    cost = rng.integers(1, max_cost + 1, size=(rows, cols), dtype=np.int64)
    indptr, indices, diag = grid_csr(rows, cols)
    delays = cost.reshape(-1)[indices]
    elen = np.where(diag, np.sqrt(2.0), 1.0)
    return CostGrid(cost, indptr, indices, np.ascontiguousarray(delays), elen)
