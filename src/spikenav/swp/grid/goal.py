"""The goal-directed spike wave (A* as a first-spike wave) on grid models, and ``Model.plan`` on it.

:class:`GoalLayout` keeps a grid model's delays as two small integers per cell (entering it by a
straight or by a diagonal step), :class:`GoalQuery` runs :func:`~spikenav.swp.grid._goal_kernels.goal_wave`
on them (reduced delays ``D - h(u) + h(v)``, exact), and :class:`GoalPlan` is the prepared
point-to-point plan that :meth:`spikenav.model.Model.plan` uses on metric grid maps.

A goal-directed plan's ``spikes`` and ``synaptic_events`` are the reduced wave's (the neurons
that fired up to the goal's step, the deliveries arriving by then), ``steps`` the goal's
first-spike time on the original delays (= the route's delay cost), and ``first_spike`` is None:
the reduced wave leaves most neurons silent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from spikenav.core.graph import NEIGHBOURS_8, WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.swp._model import PlannedModel, Where
from spikenav.swp._queue import bucket_mask
from spikenav.swp._trace import follow_dirs
from spikenav.swp._types import I64Array, IntArray
from spikenav.swp.grid import _goal_kernels as goal_kernels
from spikenav.swp.grid._kernels import edge_ids
from spikenav.swp.grid.layout import padded_cells

if TYPE_CHECKING:
    from spikenav.planners.base import PlanResult

#: The heuristic is used when at least this share of the neurons are entered at the least delay.
HEURISTIC_MIN_SHARE = 0.5


@dataclass
class GoalLayout:
    """A grid model's delays per padded cell: ``dstr`` (entered straight) and ``ddia`` (diagonally),
    0 = no neuron, kept packed in ``dpack``; ``cells`` the padded cell of every node (None: a full
    grid, node ``r * cols + c``).

    Examples
    --------
    >>> from spikenav.swp.grid import GoalLayout
    >>> import numpy as np
    >>> L = GoalLayout.from_cell_costs(np.array([[1, 1, 1], [1, 9, 1]]))
    >>> L.shape, L.n_nodes
    ((2, 3), 6)
    """

    shape: tuple[int, int]
    dstr: IntArray | None
    ddia: IntArray | None
    cells: IntArray | None

    def __post_init__(self) -> None:
        if self.dstr is None or self.ddia is None:
            raise ValueError("a goal layout is made from its straight and diagonal delays")
        if max(int(self.dstr.max(initial=0)), int(self.ddia.max(initial=0))) > 0xFFFF:
            raise ValueError("goal-directed delays are below 65536")
        self.dpack: IntArray | None = self.dstr.astype(np.uint32) | (self.ddia.astype(np.uint32) << 16)
        pos_s, pos_d = self.dstr[self.dstr > 0], self.ddia[self.ddia > 0]
        self.max_delay = int(max(pos_s.max(initial=1), pos_d.max(initial=1)))
        s = int(pos_s.min()) if pos_s.size else int(pos_d.min(initial=1))
        dg = int(pos_d.min()) if pos_d.size else 2 * s
        self.s, self.dg = s, min(dg, 2 * s)  # the heuristic's straight and diagonal step (consistent)
        #: share of the neurons entered straight at the least delay (how nearly exact the heuristic is)
        self.share_at_min = float(np.count_nonzero(pos_s == s) / pos_s.size) if pos_s.size else 0.0
        self.dstr = self.ddia = None  # packed into dpack

    @property
    def wp(self) -> int:
        """Width of the padded grid (``cols + 2``): the row stride of padded cell indices."""
        return self.shape[1] + 2

    @property
    def n_nodes(self) -> int:
        """Number of nodes (neurons)."""
        return self.shape[0] * self.shape[1] if self.cells is None else len(self.cells)

    def cells_of(self, nodes: npt.ArrayLike) -> I64Array:
        """Return the padded cell index of each node in ``nodes``."""
        nodes = np.asarray(nodes, np.int64)
        if self.cells is not None:
            picked: I64Array = self.cells[nodes].astype(np.int64)
            return picked
        r, c = np.divmod(nodes, self.shape[1])
        cells: I64Array = (r + 1) * self.wp + c + 1
        return cells

    def nodes_of(self, cells: npt.ArrayLike) -> I64Array:
        """Return the node of each padded cell in ``cells`` (the inverse of :meth:`cells_of`)."""
        cells = np.asarray(cells, np.int64)
        if self.cells is None:
            r, c = np.divmod(cells, self.wp)
            nodes: I64Array = (r - 1) * self.shape[1] + c - 1
            return nodes
        return np.searchsorted(self.cells, cells.astype(self.cells.dtype)).astype(np.int64)

    @classmethod
    def from_cell_costs(cls, cost: npt.ArrayLike, metric_units: int | None = None) -> GoalLayout:
        """A full grid whose every cell is a neuron: entering ``(r, c)`` costs ``cost[r, c]``
        (integer delays >= 1), or with ``metric_units`` ``round(units * cost * f)``, ``f`` = 1 or sqrt(2).
        """
        cost = np.asarray(cost)
        if cost.size == 0 or float(cost.min()) <= 0:
            raise ValueError("cell costs are positive")
        units = (1.0, 1.0) if metric_units is None else (float(metric_units), float(metric_units) * np.sqrt(2.0))
        top = max(1, int(np.ceil(float(cost.max()) * units[1])))
        if top > 0xFFFF:
            raise ValueError("goal-directed delays are below 65536")
        rows, cols = cost.shape
        tables = [np.zeros((rows + 2, cols + 2), np.uint16) for _ in units]
        step = max(1, (1 << 20) // max(cols, 1))  # rows at a time: no full-size float temporaries
        for r0 in range(0, rows, step):
            block = cost[r0 : r0 + step]
            for table, u in zip(tables, units):
                table[1 + r0 : 1 + r0 + len(block), 1:-1] = np.maximum(np.rint(block * u), 1)
        return cls((rows, cols), tables[0].reshape(-1), tables[1].reshape(-1), None)


def goal_layout(graph: WaypointGraph, delays: IntArray) -> GoalLayout | None:
    """The layout of a grid model whose every pair of 8-neighbouring nodes is joined both ways and
    whose delays depend only on the cell entered and the step's kind; None for any other graph.

    Parameters
    ----------
    graph : spikenav.core.graph.WaypointGraph
        The model's graph.
    delays : numpy.ndarray
        Integer delay of each edge (1..65535).

    Returns
    -------
    GoalLayout or None

    Examples
    --------
    >>> from spikenav.swp.grid import goal_layout
    >>> import spikenav
    >>> m = spikenav.Model.grid(3, 4)
    >>> goal_layout(m.graph, m.costmap().delays).shape
    (3, 4)
    """
    rows, cols = graph.shape or (0, 0)  # (None: an empty graph)
    n = graph.n_nodes
    if n < 2 or (rows + 2) * (cols + 2) > 2**31 - 2 or len(delays) != graph.n_edges:
        return None
    delays = np.ascontiguousarray(delays, np.int64)
    if delays.min() < 1 or delays.max() > 0xFFFF:
        return None
    wp = cols + 2
    cells = padded_cells(graph, wp)
    if cells is None:
        return None
    nc = (rows + 2) * wp
    dstr, ddia = np.zeros(nc, np.uint16), np.zeros(nc, np.uint16)
    if not goal_kernels.scan_edges(
        np.ascontiguousarray(graph.indptr, np.int64),
        np.ascontiguousarray(graph.indices, np.int64),
        cells,
        delays,
        wp,
        dstr,
        ddia,
    ):
        return None
    return GoalLayout((rows, cols), dstr, ddia, None if n == rows * cols else cells.astype(np.int32))


class GoalQuery:
    """Point-to-point goal-directed waves on one :class:`GoalLayout`: ``gq(s, g)`` -> node path.

    ``heuristic``: True (A*'s octile heuristic), False (none: the plain wave) or None (default:
    the heuristic when at least :data:`HEURISTIC_MIN_SHARE` of the neurons are entered at the
    map's least delay, where it is nearly exact; else none, and the wave's windows are as wide as
    the least delay, which a weak heuristic would force down to one step).

    Parameters
    ----------
    layout : GoalLayout
        The grid model's delays.
    heuristic : bool or None
        As above.

    Examples
    --------
    >>> from spikenav.swp.grid import GoalLayout, GoalQuery
    >>> import numpy as np
    >>> gq = GoalQuery(GoalLayout.from_cell_costs(np.array([[1, 1, 1], [1, 9, 1]])))
    >>> gq(0, 5).tolist()  # the same path as the plain wave's
    [0, 1, 5]
    """

    def __init__(self, layout: GoalLayout, heuristic: bool | None = None):
        self.layout = L = layout
        nc = (L.shape[0] + 2) * L.wp
        if heuristic is None:
            heuristic = L.share_at_min >= HEURISTIC_MIN_SHARE
        self.heuristic = heuristic
        # windows of 2**shift steps: at most the least (reduced) delay
        self.shift = 0 if heuristic else max(int(min(L.s, L.dg)).bit_length() - 1, 0)
        self.mask = bucket_mask((2 * L.max_delay >> self.shift) + 1)
        if L.dpack is None:
            raise ValueError("the layout's delays are kept by another GoalQuery already")
        self.state = L.dpack.astype(np.int64)  # per cell: time (high word) | delays (low word)
        L.dpack = None  # kept in state
        self.state |= np.int64(goal_kernels.UNREACHED) << 32
        self.pdir = np.zeros(nc, np.uint8)
        self.head = np.empty(self.mask + 1, np.int64)
        self._entries(max(L.n_nodes // 2, 1024))
        self.path = np.empty(L.n_nodes + 1, np.int64)
        self._off = np.array([a * L.wp + b for a, b in NEIGHBOURS_8], np.int64)
        self.last = (-1, 0, 0)  # (goal_time, spikes, events) of the last wave

    def _entries(self, cap: int) -> None:
        self.ent_cell = np.empty(cap, np.int32)
        self.ent_next: IntArray = np.empty(cap, np.int32 if cap < 2**31 - 1 else np.int64)

    def __call__(self, source: int, goal: int) -> I64Array:
        """The node path ``source -> goal`` (start first); raises NoPathError when the goal never fires."""
        L = self.layout
        if not (0 <= source < L.n_nodes and 0 <= goal < L.n_nodes):
            raise ValueError("source/goal out of range")
        s, g = (_padded_cell(L, v) for v in (source, goal))
        hs, hd = (L.s, L.dg) if self.heuristic else (0, 0)
        while True:
            gt, spikes, events, used = goal_kernels.goal_wave(
                self.state,
                L.wp,
                s,
                g,
                hs,
                hd,
                self.shift,
                self.mask,
                self.pdir,
                self.ent_cell,
                self.ent_next,
                self.head,
            )
            if used == -2:
                raise OverflowError("a first-spike time passed 31 bits: the goal-directed wave cannot plan this query")
            if used >= 0:
                break
            self._entries(2 * len(self.ent_cell))
        self.last = (int(gt), int(spikes), int(events))
        if gt < 0:
            from spikenav.core.errors import NoPathError

            raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
        k = follow_dirs(self.pdir, self._off, s, g, self.path)
        return L.nodes_of(self.path[:k])


def _padded_cell(layout: GoalLayout, node: int) -> int:
    """:meth:`GoalLayout.cells_of` of one node, in Python integers (a query's two ends)."""
    if layout.cells is not None:
        return int(layout.cells[node])
    r, c = divmod(int(node), layout.shape[1])
    return (r + 1) * layout.wp + c + 1


class GoalPlan:
    """The prepared goal-directed ``Model.plan`` of a grid model for one cost map.

    ``plan`` returns the :class:`~spikenav.planners.base.PlanResult`, None when the query is not
    for it (the general path then plans or reports the error), or False when the model's layers
    changed since it was built.
    """

    def __init__(self, model: PlannedModel, costmap: CostMap, layout: GoalLayout):
        self.model_layers = model.layers
        self.version = model.layers.version
        self.graph = model.graph
        self.costmap = costmap
        self.query = GoalQuery(layout)
        self._rowcol = _Cells(model.graph.rowcol)

    @classmethod
    def build(cls, model: PlannedModel, costmap: CostMap) -> GoalPlan | None:
        """Return the goal-directed plan of ``model`` for ``costmap``, or None if the model is not a grid model."""
        layout = goal_layout(model.graph, costmap.delays)
        return None if layout is None else cls(model, costmap, layout)

    def plan(self, model: PlannedModel, start: Where, goal: Where) -> PlanResult | Literal[False] | None:
        """Plan ``start -> goal`` with the goal-directed wave.

        Returns
        -------
        PlanResult, False or None
            The plan; False if the model's layers changed since this was built (rebuild it); None if
            the query is not for it (same start and goal, or a place with no waypoint), so that the
            general path plans or reports the error.
        """
        from spikenav.planners.base import PlanResult

        if model.layers is not self.model_layers or model.layers._stamp != self.version:
            return False
        try:
            s, g = model.node(start), model.node(goal)
        except Exception:  # a cell with no waypoint, a bad type: the general path reports it
            return None
        if s == g:
            return None
        from spikenav.core.errors import NoPathError

        try:
            nodes = self.query(s, g)
        except OverflowError:  # a route too long for 31-bit times: the general path plans it
            return None
        except NoPathError:
            raise NoPathError(f"no path from {self.graph.cell(s)} to {self.graph.cell(g)}") from None
        gt, spikes, events = self.query.last
        graph, cm = self.graph, self.costmap
        edges = np.empty(len(nodes) - 1, np.int64)
        edge_ids(graph.indptr, graph.indices, nodes, edges)
        step = np.diff(graph.xy[nodes], axis=0)
        length = float(np.sqrt((step * step).sum(axis=1)).sum())  # numpy.linalg.norm's sum, without its overhead
        r = object.__new__(PlanResult)
        # as swp.event.fastplan's results: fields left out take their class defaults; the path's (row, col)
        # cells are made on first read (PlanResult.path reads them from "_cells"); the goal's first
        # spike on the original delays is the route's delay cost (the kernel's exact sum)
        r.__dict__ = {
            "nodes": nodes.tolist(),
            "_cells": self._rowcol,
            "delay_cost": gt,
            "normalized_cost": float(cm.values[edges].sum()),
            "length_m": length,
            "planner": "swp",
            "spikes": spikes,
            "steps": gt,
            "first_spike": None,
            "_events": events,
        }
        return r


class _Cells:
    """``cells[node]`` -> ``(row, col)``, read on demand (a list of every node's cell would cost a
    million tuples on a large map).
    """

    def __init__(self, rowcol: IntArray):
        self.rowcol = rowcol

    def __getitem__(self, node: int) -> tuple[int, int]:
        r, c = self.rowcol[node]
        return int(r), int(c)


class NoGoalPlan:
    """Stands in for a :class:`GoalPlan` on a metric model that is not a grid model (so that the
    check is made once per layers' version): every query goes the general path.
    """

    def __init__(self, model: PlannedModel):
        self.model_layers, self.version = model.layers, model.layers.version

    def plan(self, model: PlannedModel, start: Where, goal: Where) -> Literal[False] | None:
        """Return False if the model's layers changed since this was made, else None (plan the general way)."""
        return False if model.layers is not self.model_layers or model.layers._stamp != self.version else None
