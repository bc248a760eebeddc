"""Waypoint graph: nodes on a grid (or at arbitrary positions) and directed edges as CSR arrays.

One node per waypoint (one SWP neuron per node), one directed edge per synapse. Nothing here
keeps a Python object per node: every attribute is a numpy array indexed by node id or edge id,
in the style of :mod:`scipy.sparse.csgraph`.

Coordinates
-----------
* ``rowcol``  (n, 2) int   grid row and column (row grows southwards, as the authors' grid).
* ``xy``      (n, 2) float local east/north metres in a tangent plane at ``origin``.
* ``latlon``  (n, 2) float geodetic degrees, or ``None`` when the graph has no geodetic anchor.

Conversions between local metres and geodetic coordinates are :mod:`spikenav.core.geodesy`;
the layouts the constructors build from are :mod:`spikenav.core.layout`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from spikenav.core.arrays import FloatArray, IntArray
from spikenav.core.errors import SpikenavError
from spikenav.core.geodesy import enu_to_geodetic, geodetic_to_enu, haversine_m
from spikenav.core.layout import (
    DEFAULT_CONNECT_RADIUS_M,
    NEIGHBOURS_8,
    csc_of,
    csr_from_pairs,
    csr_order,
    csr_problem,
    edge_lengths,
    grid_layout,
    least_parallel,
    least_weight_steps,
    multi_csr,
    nearest_rows,
    radius_pairs,
    reverse_edges,
)

# The coordinate conversions, the grid constants and csr_order were defined here first; they
# stay importable from this module.
__all__ = [
    "DEFAULT_CONNECT_RADIUS_M",
    "NEIGHBOURS_8",
    "GraphError",
    "WaypointGraph",
    "csr_order",
    "enu_to_geodetic",
    "geodetic_to_enu",
    "haversine_m",
]

_T = TypeVar("_T")


class GraphError(SpikenavError, ValueError):
    """The graph cannot be built from the given input, or a node does not exist."""


@dataclass(frozen=True, eq=False)
class WaypointGraph:
    """Waypoints and the directed connections between them.

    Parameters
    ----------
    rowcol : (n, 2) int array
        Grid coordinates of each node. Node ids are positions in this array.
    xy : (n, 2) float array
        Local east/north metres.
    indptr, indices : int arrays
        CSR adjacency: the out-neighbours of node ``i`` are ``indices[indptr[i]:indptr[i+1]]``,
        sorted ascending. Edge ``e`` is the ``e``-th entry of ``indices``.
    latlon : (n, 2) float array, optional
        Geodetic coordinates in degrees.
    origin : (lat, lon), optional
        Geodetic anchor of the local frame.
    shape : (rows, cols), optional
        Size of the underlying grid.
    multi : bool
        A multigraph (a Nav2 route graph): self-loops and parallel edges (several synapses
        ``i -> j``, each its own edge id, in the order given) are allowed. Without it every
        edge joins two different nodes and no pair twice.

    Raises
    ------
    GraphError
        If the arrays do not make a graph (sizes, CSR order, self-loops, no nodes).

    Examples
    --------
    A 3 x 4 grid, 5 m apart, without the cell (1, 1):

    >>> from spikenav.core import WaypointGraph
    >>> g = WaypointGraph.grid(3, 4, spacing_m=5.0, removed=[(1, 1)])
    >>> g
    WaypointGraph(n_nodes=11, n_edges=42, shape=(3, 4))
    >>> g.node((2, 3)), g.cell(10)
    (10, (2, 3))
    >>> g.neighbours(g.node((0, 0))).tolist()
    [1, 4]
    >>> float(g.edge_length_m[g.edge_id(0, 1)])
    5.0
    >>> g.node((1, 1))
    Traceback (most recent call last):
    ...
    spikenav.core.graph.GraphError: no waypoint at (1, 1) in this 3x4 map (a removed cell); nearest waypoints: ...
    """

    rowcol: IntArray
    xy: FloatArray
    indptr: IntArray
    indices: IntArray
    latlon: FloatArray | None = None
    origin: tuple[float, float] | None = None
    shape: tuple[int, int] | None = None
    multi: bool = False
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        rowcol = np.ascontiguousarray(self.rowcol, dtype=np.int64).reshape(-1, 2)
        n = len(rowcol)
        xy = np.ascontiguousarray(self.xy, dtype=np.float64).reshape(-1, 2)
        indptr = np.ascontiguousarray(self.indptr, dtype=np.int64)
        indices = np.ascontiguousarray(self.indices, dtype=np.int64)
        if len(xy) != n:
            raise GraphError(f"xy has {len(xy)} rows, rowcol has {n}")
        if n == 0:
            raise GraphError("the waypoint graph is empty (no waypoints)")
        problem = csr_problem(n, indptr, indices, self.multi)
        if problem:
            raise GraphError(problem)
        latlon = None if self.latlon is None else np.ascontiguousarray(self.latlon, dtype=np.float64).reshape(-1, 2)
        if latlon is not None and len(latlon) != n:
            raise GraphError(f"latlon has {len(latlon)} rows, rowcol has {n}")
        for name, arr in (("rowcol", rowcol), ("xy", xy), ("indptr", indptr), ("indices", indices), ("latlon", latlon)):
            if arr is not None:
                arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.origin is not None:
            object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        if self.shape is not None:
            object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        elif n:
            object.__setattr__(self, "shape", (int(rowcol[:, 0].max()) + 1, int(rowcol[:, 1].max()) + 1))

    # ------------------------------------------------------------------ construction
    # Model.grid (spikenav.model) repeats these parameters, so its signature documents itself.
    @classmethod
    def grid(
        cls,
        rows: int,
        cols: int,
        spacing_m: float = 5.0,
        removed: Iterable[tuple[int, int]] = (),
        origin: tuple[float, float] | None = None,
        rotation_deg: float = 0.0,
    ) -> WaypointGraph:
        """A ``rows x cols`` grid with 8-neighbour connections, minus ``removed`` cells.

        Row 0 is the northern edge and column 0 the western edge; ``rotation_deg`` turns the
        grid counter-clockwise about node (0, 0). With an ``origin`` the nodes get (lat, lon).
        """
        if rows < 1 or cols < 1:
            raise GraphError(f"grid must have at least one row and column, got {rows}x{cols}")
        if not spacing_m > 0:
            raise GraphError(f"spacing must be positive, got {spacing_m}")
        keep = np.ones((rows, cols), dtype=bool)
        for r, c in {(int(r), int(c)) for r, c in removed}:
            if not (0 <= r < rows and 0 <= c < cols):
                raise GraphError(f"removed cell {(r, c)} is outside the {rows}x{cols} grid")
            keep[r, c] = False
        rowcol, xy, src, dst = grid_layout(keep, spacing_m, rotation_deg)
        latlon = enu_to_geodetic(xy, origin) if origin is not None else None
        indptr, indices = csr_from_pairs(len(rowcol), src, dst)
        return cls(rowcol, xy, indptr, indices, latlon=latlon, origin=origin, shape=(rows, cols))

    @classmethod
    def from_coordinates(
        cls,
        rowcol: Sequence[tuple[int, int]] | npt.ArrayLike,
        *,
        latlon: npt.ArrayLike | None = None,
        xy: npt.ArrayLike | None = None,
        radius_m: float = DEFAULT_CONNECT_RADIUS_M,
        origin: tuple[float, float] | None = None,
        shape: tuple[int, int] | None = None,
    ) -> WaypointGraph:
        """Nodes at given positions, connected both ways when closer than ``radius_m``.

        Give either ``latlon`` (degrees; local metres are computed with pymap3d around
        ``origin``, by default the first node) or ``xy`` (local metres).
        """
        rowcol = np.asarray(rowcol, dtype=np.int64).reshape(-1, 2)
        if (latlon is None) == (xy is None):
            raise GraphError("give exactly one of latlon or xy")
        if latlon is not None:
            latlon = np.asarray(latlon, dtype=np.float64).reshape(-1, 2)
            if origin is None:
                origin = (float(latlon[0, 0]), float(latlon[0, 1]))
            xy = geodetic_to_enu(latlon, origin)
        else:
            xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
            if origin is not None:
                latlon = enu_to_geodetic(xy, origin)
        if len(xy) != len(rowcol):
            raise GraphError("rowcol and coordinates differ in length")
        src, dst = radius_pairs(xy, radius_m)
        indptr, indices = csr_from_pairs(len(rowcol), src, dst)
        return cls(rowcol, xy, indptr, indices, latlon=latlon, origin=origin, shape=shape)

    @classmethod
    def from_edges(
        cls, rowcol: npt.ArrayLike, xy: npt.ArrayLike, src: npt.ArrayLike, dst: npt.ArrayLike, **kwargs: Any
    ) -> WaypointGraph:
        """Nodes and an explicit list of directed edges ``src[k] -> dst[k]`` (any order; with
        ``multi=True`` every pair is kept, parallel ones in the order given: see :func:`csr_order`).
        """
        nodes, coords = np.asarray(rowcol, np.int64), np.asarray(xy, np.float64)
        n = len(nodes.reshape(-1, 2))
        pairs = multi_csr if kwargs.get("multi") else csr_from_pairs
        indptr, indices = pairs(n, np.asarray(src), np.asarray(dst))
        return cls(nodes, coords, indptr, indices, **kwargs)

    # ------------------------------------------------------------------ sizes
    @property
    def n_nodes(self) -> int:
        """Number of waypoints (nodes)."""
        return len(self.rowcol)

    @property
    def n_edges(self) -> int:
        """Number of directed edges."""
        return len(self.indices)

    def __len__(self) -> int:
        return self.n_nodes

    def __repr__(self) -> str:
        return f"WaypointGraph(n_nodes={self.n_nodes}, n_edges={self.n_edges}, shape={self.shape})"

    # ------------------------------------------------------------------ derived arrays (cached)
    def _cached(self, key: str, make: Callable[[], _T]) -> _T:
        if key not in self._cache:
            value = make()
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            self._cache[key] = value
        cached: _T = self._cache[key]
        return cached

    def _grid_shape(self) -> tuple[int, int]:
        assert self.shape is not None  # __post_init__ sets it from rowcol when not given
        return self.shape

    @property
    def edge_src(self) -> IntArray:
        """Source node of each edge."""
        return self._cached(
            "edge_src", lambda: np.repeat(np.arange(self.n_nodes, dtype=np.int64), np.diff(self.indptr))
        )

    @property
    def edge_dst(self) -> IntArray:
        """Target node of each edge (same as ``indices``)."""
        return self.indices

    @property
    def edge_length_m(self) -> FloatArray:
        """Length of each edge in metres: haversine when the graph is geodetic, else planar."""
        return self._cached("edge_length_m", lambda: edge_lengths(self.xy, self.latlon, self.edge_src, self.indices))

    @property
    def in_indptr(self) -> IntArray:
        """CSC row pointer: the edges into node ``i`` are ``in_edges[in_indptr[i]:in_indptr[i+1]]``."""
        return self._in()[0]

    @property
    def in_edges(self) -> IntArray:
        """Edge ids grouped by target node, sources ascending within a target."""
        return self._in()[1]

    def _in(self) -> tuple[IntArray, IntArray]:
        def make() -> tuple[IntArray, IntArray]:
            ptr, order = csc_of(self.n_nodes, self.edge_src, self.indices)
            order.setflags(write=False)
            ptr.setflags(write=False)
            return ptr, order

        return self._cached("in", make)

    @property
    def reverse_edge(self) -> IntArray:
        """For edge ``i -> j`` the id of ``j -> i``, or -1 when the graph has no such edge."""
        return self._cached("reverse_edge", lambda: reverse_edges(self.n_nodes, self.edge_src, self.indices))

    @property
    def node_at(self) -> IntArray:
        """(rows, cols) array of node ids, -1 where a grid cell has no node."""

        def make() -> IntArray:
            rows, cols = self._grid_shape()
            grid = -np.ones((rows, cols), dtype=np.int64)
            grid[self.rowcol[:, 0], self.rowcol[:, 1]] = np.arange(self.n_nodes)
            return grid

        return self._cached("node_at", make)

    # ------------------------------------------------------------------ lookups
    def node(self, rc: tuple[int, int] | Sequence[int]) -> int:
        """Node id of grid cell ``(row, col)``.

        Raises
        ------
        GraphError
            If there is no waypoint at that cell.
        """
        try:
            r, c = (int(v) for v in rc)
        except (TypeError, ValueError):
            raise GraphError(f"a waypoint is given as (row, col), got {rc!r}") from None
        rows, cols = self._grid_shape()
        if not (0 <= r < rows and 0 <= c < cols) or self.node_at[r, c] < 0:
            where = "a removed cell" if 0 <= r < rows and 0 <= c < cols else "outside the grid"
            near = ", ".join(f"({a}, {b})" for a, b in self.nearest_cells((r, c)))
            raise GraphError(
                f"no waypoint at ({r}, {c}) in this {rows}x{cols} map ({where})"
                + (f"; nearest waypoints: {near}" if near else "")
            )
        return int(self.node_at[r, c])

    def nearest_cells(self, rc: tuple[int, int], k: int = 3) -> list[tuple[int, int]]:
        """The ``k`` waypoints nearest to grid cell ``rc`` (row/column distance, ties: lower id)."""
        if self.n_nodes == 0:
            return []
        return [self.cell(int(i)) for i in nearest_rows(self.rowcol, rc, k)]

    def cell(self, node: int) -> tuple[int, int]:
        """``(row, col)`` of a node id."""
        r, c = self.rowcol[int(node)]
        return (int(r), int(c))

    def neighbours(self, node: int) -> IntArray:
        """Out-neighbours of ``node``."""
        return self.indices[self.indptr[node] : self.indptr[node + 1]]

    def edge_id(self, i: int, j: int) -> int:
        """Id of the edge ``i -> j``.

        Raises
        ------
        GraphError
            If the nodes are not connected.
        """
        lo, hi = self.indptr[i], self.indptr[i + 1]
        k = lo + int(np.searchsorted(self.indices[lo:hi], j))
        if k >= hi or self.indices[k] != j:
            raise GraphError(f"no edge {self.cell(i)} -> {self.cell(j)}")
        return int(k)

    def path_edges(self, nodes: Sequence[int], weights: npt.ArrayLike | None = None) -> IntArray:
        """Edge ids along a node path (raises :class:`GraphError` on a missing step).

        Of parallel edges (a multigraph) the step takes the one of least ``weights`` (the
        synapse whose spike arrives first; ties: the lowest edge id), or the first without weights.
        """
        edges = np.array([self.edge_id(a, b) for a, b in zip(nodes[:-1], nodes[1:])], dtype=np.int64)
        if self.multi and weights is not None and len(edges):
            return least_weight_steps(self.indptr, self.indices, nodes, edges, weights)
        return edges

    def is_grid(self) -> bool:
        """Whether every edge joins 8-neighbouring cells (a grid map, where :meth:`grid_distance`
        means steps); a route graph's cells are only its node order.
        """
        rc = self.rowcol
        return bool(self.n_edges == 0 or np.all(np.max(np.abs(rc[self.indices] - rc[self.edge_src]), axis=1) == 1))

    def grid_distance(self, a: int | npt.NDArray[np.integer[Any]], b: int | npt.NDArray[np.integer[Any]]) -> IntArray:
        """Chebyshev distance on the grid (number of 8-neighbour steps without obstacles)."""
        steps: IntArray = np.max(np.abs(self.rowcol[a] - self.rowcol[b]), axis=-1)
        return steps

    def to_csr_matrix(self, weights: npt.ArrayLike) -> Any:
        """The graph as a :class:`scipy.sparse.csr_matrix` with the given per-edge weights (of a
        multigraph's parallel edges the least; scipy would add them; self-loops are dropped, as
        they never shorten a path and a zero self-loop weight would read as no edge).
        """
        from scipy.sparse import csr_matrix

        if self.multi:
            rows, cols, least = least_parallel(self.n_nodes, self.edge_src, self.indices, weights)
            return csr_matrix((least, (rows, cols)), shape=(self.n_nodes,) * 2)
        return csr_matrix((np.asarray(weights, dtype=np.float64), self.indices, self.indptr), shape=(self.n_nodes,) * 2)
