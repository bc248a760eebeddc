"""A grid map kept as a grid: per-cell arrays instead of explicit edges.

An imported map_server map is an 8-connected grid (:func:`grid_graph`):
its synapses follow from which cells are waypoints, and every layer's cost is the cost of the
cell a synapse enters. :class:`GridMap` holds just that, a few bytes per cell:

* ``nodes`` (H, W) bool: the cells that are waypoints;
* ``cells`` (H, W) int8: the map's occupancy as map_server read it (-1 unknown, 0..100), so
  an export writes unknown cells back as unknown;
* one (H, W) array per layer: ``uint8`` levels ``L`` (cost ``1 + L / 11``, the occupancy
  levels an imported map has) or ``float64`` costs (a speed mask, a learned layer).

The model file stores it as these arrays (:mod:`spikenav.formats.modelfile`, ``storage: grid``);
:meth:`GridMap.to_model` builds the waypoint graph when a model is loaded to plan, and
:meth:`GridMap.from_model` recognises a model that is still such a grid.
"""

from __future__ import annotations

import numpy as np

from spikenav.core.graph import NEIGHBOURS_8, WaypointGraph
from spikenav.core.layers import CostLayers, LayerError
from spikenav.formats.nav2.map_server import OCCUPIED, UNKNOWN, MapError

#: How a grid map's moves cost: ``metric`` (length in metres times the cell cost, diagonals
#: sqrt 2) or ``cell`` (the cell entered). Defined here, not beside the metric kernels, because
#: those load numba and an import that does not plan needs none.
COST_MODES = ("metric", "cell")

#: Memory a grid model takes per waypoint once loaded to plan on (graph arrays, 8 synapses with
#: per-layer costs, the cost map, the grid engine's layout): 400 measured on a 4000 x 4000 map
#: (15.4 M waypoints, load and a corner-to-corner plan), plus a 10% margin.
PLAN_BYTES_PER_NODE = 440
#: Most waypoints of a grid model (a 8000 x 8000 map): past the 16 million cells Nav2 users plan on.
MAX_GRID_NODES = 64_000_000
#: Occupancy 0..99 -> cost 1..10 (``1 + level / 11``).
LEVELS_PER_COST = 11.0


def grid_graph(keep: np.ndarray, resolution: float, origin=(0.0, 0.0, 0.0)) -> WaypointGraph:
    """8-connected graph of the ``True`` cells of ``keep`` (row 0 = top of the map), in the map frame."""
    H, W = keep.shape
    rr, cc = np.nonzero(keep)
    n = len(rr)
    if n == 0:
        raise MapError("the map has no free cell: nothing to plan on")
    node_at = np.full((H + 2) * (W + 2), -1, np.int64)  # padded by one ring, flat
    base = (rr + 1) * (W + 2) + (cc + 1)
    node_at[base] = np.arange(n)
    tgt = np.empty((n, 8), np.int64)
    for k, (dr, dc) in enumerate(NEIGHBOURS_8):
        np.take(node_at, base + (dr * (W + 2) + dc), out=tgt[:, k])
    ok = tgt >= 0
    indptr = np.zeros(n + 1, np.int64)
    np.cumsum(ok.sum(axis=1), out=indptr[1:])
    indices = tgt[ok]  # per source in direction order = ascending ids (row-major numbering)
    del tgt, ok, node_at, base
    rowcol = np.column_stack([rr, cc])
    return WaypointGraph(rowcol, grid_xy(rowcol, H, resolution, origin), indptr, indices, shape=(H, W))


def grid_xy(rowcol: np.ndarray, rows: int, resolution: float, origin) -> np.ndarray:
    """Cell centres in the map frame (``origin`` = pose of the lower-left corner, yaw applied)."""
    ox, oy, yaw = (float(v) for v in origin)
    u = (rowcol[:, 1] + 0.5) * resolution
    v = (rows - rowcol[:, 0] - 0.5) * resolution
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.column_stack([ox + cy * u - sy * v, oy + sy * u + cy * v])


def level_cost(level: np.ndarray) -> np.ndarray:
    """Cost 1..10 of occupancy levels 0..99."""
    return 1.0 + np.asarray(level, np.float64) / LEVELS_PER_COST


def derived_levels(cells: np.ndarray) -> np.ndarray:
    """The cost levels of an imported map's occupancy: the occupancy 0..99 itself (cost
    ``1 + occupancy / 11``), 0 (cost 1) for unknown cells (free only with ``--unknown free``) and
    for occupied ones (never entered).
    """
    return np.where((cells >= 0) & (cells <= 99), cells, 0).astype(np.uint8)


def as_levels(cost: np.ndarray) -> np.ndarray | None:
    """``cost`` as uint8 levels when every value is exactly ``1 + L / 11`` for a level 0..99, else None."""
    c = np.asarray(cost, np.float64)
    lv = np.rint((c - 1.0) * LEVELS_PER_COST)
    if not np.all((lv >= 0) & (lv <= 99)):
        return None
    lv = lv.astype(np.uint8)
    return lv if np.array_equal(level_cost(lv), c) else None


def cells_of_planes(planes: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The int8 occupancy (-1, 0, 100) of free and occupied bit planes (``numpy.packbits`` order)."""
    n = shape[0] * shape[1]
    free, occupied = (np.unpackbits(p, count=n).view(np.int8) for p in planes)
    cells = occupied * np.int8(OCCUPIED + 1)  # 101 occupied, then free 1, unknown 0; minus 1
    cells += free
    cells -= 1
    return cells.reshape(shape)


def edge_count(nodes: np.ndarray) -> int:
    """Directed edges of the 8-connected grid graph of ``nodes`` (twice the neighbour pairs:
    right, down-left, down, down-right), counted in one reused buffer.
    """
    H, W = nodes.shape
    buf = np.empty(H * W, np.bool_)
    pairs = 0
    for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):
        a = nodes[: H - dr, max(-dc, 0) : W - max(dc, 0)]
        b = nodes[dr:, max(dc, 0) : W + min(dc, 0) if dc < 0 else W]
        out = buf[: a.size].reshape(a.shape)
        np.logical_and(a, b, out=out)
        pairs += int(np.count_nonzero(out))
    return 2 * pairs


class GridMap:
    """See the module notes. ``layers`` maps each name to its (H, W) levels or costs, or to None:
    the occupancy levels :func:`derived_levels` of ``cells`` (an import's own layer, not stored).

    ``planes`` are the free and occupied bit planes of a trinary map's cells (``grid_cell_planes``),
    when an import made them in its pass over the pixels. The cells may then be left out
    (``cells=None``): they are made from the planes when first read, read-only, so that the two
    cannot disagree; assigning ``cells`` drops the planes.
    """

    def __init__(
        self,
        nodes: np.ndarray,
        cells: np.ndarray | None,
        layers: dict,
        resolution: float,
        origin: tuple,
        meta: dict | None = None,
        planes: np.ndarray | None = None,
    ) -> None:
        if cells is None and planes is None:
            raise ValueError("a GridMap needs its cells or their planes")
        self.nodes, self.layers, self.resolution, self.origin = nodes, layers, resolution, origin
        self.meta = {} if meta is None else meta
        self._cells, self.planes = cells, planes

    @property
    def cells(self) -> np.ndarray:
        """The (H, W) int8 occupancy: -1 unknown, 0..100."""
        if self._cells is None:
            assert self.planes is not None  # the constructor asks for one of the two
            self._cells = cells_of_planes(self.planes, self.shape)
            self._cells.flags.writeable = False
        return self._cells

    @cells.setter
    def cells(self, value: np.ndarray) -> None:
        self._cells, self.planes = value, None

    def stored_planes(self) -> np.ndarray | None:
        """The planes the import made, while its cells are unchanged (read-only); else None."""
        if self.planes is not None and (self._cells is None or not self._cells.flags.writeable):
            return self.planes
        return None

    @property
    def shape(self) -> tuple[int, int]:
        """The grid's ``(H, W)``."""
        return tuple(self.nodes.shape)

    @property
    def n_nodes(self) -> int:
        """Number of waypoints (cells set in ``nodes``)."""
        return int(np.count_nonzero(self.nodes))

    @property
    def n_edges(self) -> int:
        """Number of directed edges of the 8-connected graph of the waypoints."""
        return edge_count(self.nodes)

    def layer_costs(self, name: str) -> np.ndarray:
        """A layer's (H, W) float costs."""
        a = self.layers[name]
        if a is None:
            a = derived_levels(self.cells)
        return level_cost(a) if a.dtype == np.uint8 else np.asarray(a, np.float64)

    def to_parts(self):
        """``(graph, layers)``: the 8-connected waypoint graph and its per-edge cost layers."""
        g = grid_graph(self.nodes, self.resolution, self.origin)
        cell_of_node = g.rowcol[:, 0] * self.shape[1] + g.rowcol[:, 1]
        layers = CostLayers(g.n_edges, ())
        try:
            for name in self.layers:
                layers.add(name, self.layer_costs(name).ravel()[cell_of_node][g.indices])  # cost of the cell entered
        except LayerError as exc:
            raise MapError(str(exc)) from None
        return g, layers

    @classmethod
    def from_model(cls, model) -> GridMap | None:
        """The grid of a model that is still an imported map's 8-connected grid with per-cell
        costs (every synapse into a cell the same in every layer); None otherwise.
        """
        m = model.meta.get("map") if isinstance(model.meta, dict) else None
        g = model.graph
        if not isinstance(m, dict) or g.multi or g.latlon is not None or "resolution" not in m or "origin" not in m:
            return None
        res, origin = float(m["resolution"]), tuple(float(v) for v in m["origin"])
        nodes = g.node_at >= 0
        if g.n_edges != edge_count(nodes) or not g.is_grid():
            return None  # an edge was removed or added: not the full grid any more
        if not np.array_equal(grid_xy(g.rowcol, g.shape[0], res, origin), g.xy):
            return None
        layers = {}
        for name in model.layers.names:
            per = _per_cell(g, model.layers[name])
            if per is None:
                return None
            grid = np.ones(g.shape, np.float64)
            grid[g.rowcol[:, 0], g.rowcol[:, 1]] = per
            lv = as_levels(grid)
            layers[name] = lv if lv is not None else grid
        cells = getattr(model, "map_cells", None)
        if cells is None or cells.shape != g.shape:
            cells = np.where(nodes, 0, 100).astype(np.int8)
        return cls(nodes, cells, layers, res, origin, dict(model.meta))


def _per_cell(g, vals: np.ndarray) -> np.ndarray | None:
    """Per node the cost of its in-synapses, or None when they differ (a node without one: 1)."""
    out = np.ones(g.n_nodes, np.float64)
    out[g.indices] = vals  # any in-synapse's value; then check that all agree
    return out if np.array_equal(out[g.indices], vals) else None


def unknown_mask(cells: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Cells that the map left unknown and that are not waypoints."""
    return (cells == UNKNOWN) & ~nodes
