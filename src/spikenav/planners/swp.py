"""The Spiking Wavefront Planner as a :class:`~spikenav.planners.base.Planner`."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from spikenav.core.arrays import FloatArray, IntArray
from spikenav.core.errors import NoPathError
from spikenav.core.graph import GraphError, WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners.base import PlannerError, PlanResult, register
from spikenav.swp import dynamics, neurocost
from spikenav.swp import readout as readouts
from spikenav.swp.event import engine as swp_engine
from spikenav.swp.grid import GRID_ENGINE_MIN_NODES, GridQuery


@register("swp")
class SWPPlanner:
    """Plan by spreading a spike wave over the integer delays of a cost map.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Its ``delays`` are the synaptic delays.
    readout : {"causal", "legacy"}
        Path trace-back (see :mod:`spikenav.swp.readout`).
    engine : {"event", "grid", "csr", "reference"}
        ``"event"`` (default): the numba event engine, on the grid-native kernels
        (:mod:`spikenav.swp.grid.engine`) when the graph is a grid model of at least
        ``GRID_ENGINE_MIN_NODES`` nodes, else on the CSR;
        ``"grid"`` / ``"csr"`` force one of them (``"grid"`` raises on a non-grid graph);
        ``"reference"``: the literal time-stepped Eqs. 1-4 (slow; for checking).
    beta : int
        Recovery value after a spike (reference engine only; it cannot change first spikes).
    """

    name = "swp"

    def __init__(
        self,
        graph: WaypointGraph,
        costmap: CostMap,
        readout: str = "causal",
        engine: str = "event",
        beta: int = dynamics.DEFAULT_BETA,
    ) -> None:
        if readout not in readouts.READOUTS:
            raise PlannerError(f"unknown readout {readout!r}; choose causal or legacy")
        if engine not in ("event", "grid", "csr", "reference"):
            raise PlannerError(f"unknown SWP engine {engine!r}; choose event, grid, csr or reference")
        self.graph, self.costmap, self.readout, self.engine, self.beta = graph, costmap, readout, engine, beta
        self._indptr = graph.indptr
        self._indices = graph.indices
        self._delays = np.ascontiguousarray(costmap.delays, dtype=np.int64)
        self._elen_cache: FloatArray | None = None
        # The event engine: one prepared query object (checked, compact arrays and work space),
        # so that a causal plan is a single compiled call (wave + trace).
        self._grid: GridQuery | None = None
        if engine == "grid" or (engine == "event" and graph.n_nodes >= GRID_ENGINE_MIN_NODES):
            self._grid = GridQuery.from_graph(graph, self._delays, edge_length=True)
            if self._grid is None and engine == "grid":
                raise PlannerError("engine 'grid' needs a grid model (every edge between 8-neighbouring cells)")
        use_csr = engine == "csr" or (engine == "event" and self._grid is None)
        self._pq = swp_engine.PathQuery(self._indptr, self._indices, self._delays, self._elen) if use_csr else None
        self._ws = self._pq.workspace if self._pq is not None else None
        if self._grid is not None:
            self.engine = "grid"
        elif self._pq is not None:
            self.engine = "event"

    @property
    def _elen(self) -> FloatArray:
        """Edge lengths (metres), computed when first needed (the grid engine does not need them)."""
        if self._elen_cache is None:
            self._elen_cache = np.ascontiguousarray(self.graph.edge_length_m, dtype=np.float64)
        return self._elen_cache

    @property
    def query(self) -> GridQuery | swp_engine.PathQuery | None:
        """The prepared engine query object (:class:`GridQuery` or ``PathQuery``), None for the reference."""
        return self._grid if self._grid is not None else self._pq

    def spike_wave(self, start: int, goal: int) -> tuple[IntArray, int, int, IntArray | None]:
        """Run the wave; returns ``(first_spike, goal_time, spikes, parent_or_None)``."""
        if start == goal:
            t = np.full(self.graph.n_nodes, -1, np.int64)
            t[start] = 0
            return t, 0, 1, None
        if self._grid is not None:
            goal_time, spikes = self._grid.wave(start, goal)
            if goal_time < 0:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}")
            return self._grid.first_spike(), goal_time, spikes, self._grid.parents()
        if self._pq is not None and self._ws is not None:  # the event engine on the CSR
            goal_time, spikes = self._pq.wave(start, goal)
            if goal_time < 0:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}")
            ws = self._ws
            return ws.t_first, goal_time, spikes, ws.parent
        table = dynamics.simulate(self._indptr, self._indices, self._delays, start, goal, beta=self.beta)
        # spikes = first spikes on every engine; re-fires are PlanResult.refires (paper's beta)
        first = int(np.count_nonzero((table.first_spike >= 0) & (table.first_spike <= table.goal_time)))
        return table.first_spike, table.goal_time, first, None

    def plan_nodes(self, start: int, goal: int) -> IntArray:
        """Node path only (the fast path used by batch evaluation and benchmarks)."""
        q = self.query
        if q is not None and self.readout == "causal" and start != goal:
            try:
                nodes: IntArray = q(start, goal)  # one compiled call: wave until the goal fires + causal trace
                return nodes
            except NoPathError:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}") from None
        first, _, _, parent = self.spike_wave(start, goal)
        return self._read(first, parent, start, goal)

    def _read(self, first: IntArray, parent: IntArray | None, start: int, goal: int) -> IntArray:
        if start == goal:
            return np.array([start], dtype=np.int64)
        nodes: IntArray
        if self.readout == "legacy":
            nodes = readouts.legacy_path(self._indptr, self._indices, self.graph.rowcol, first, start, goal)
            return nodes
        if parent is None:
            parent, _ = readouts.causal_parents(self._indptr, self._indices, self._delays, self._elen, first, start)
        nodes = readouts.trace_parents(parent, start, goal)
        return nodes

    def plan(self, start: int, goal: int) -> PlanResult:
        """Plan ``start -> goal`` with the spike wave: the path read out, its wave and its synaptic event count."""
        if self._grid is not None and start != goal:
            return self._plan_grid(self._grid, start, goal)
        first, goal_time, spikes, parent = self.spike_wave(start, goal)
        nodes = self._read(first, parent, start, goal)
        # Synaptic events of the fire-once wave (swp.neurocost), from the first-spike times.
        _, events = neurocost.wavefront_counts(self.graph.edge_src, self._delays, first, goal_time)
        return self._result(nodes, first.copy(), goal_time, spikes, events)

    def _plan_grid(self, gq: GridQuery, start: int, goal: int) -> PlanResult:
        """:meth:`plan` on the grid engine: one compiled call (wave, per-node times, causal path),
        counts from the kernel, scores vectorised.
        """
        first = np.empty(self.graph.n_nodes, np.int64)
        if self.readout == "causal":
            try:
                nodes = gq(start, goal, times=first)
            except NoPathError:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}") from None
            last = gq.last
            assert last is not None  # the call above set it
            goal_time, spikes = last[1], last[2]
        else:
            goal_time, spikes = gq.wave(start, goal, out=first)
            if goal_time < 0:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}")
            nodes = self._read(first, None, start, goal)
        return self._result(nodes, first, goal_time, spikes, gq.events)

    def _result(self, nodes: IntArray, first: IntArray, goal_time: int, spikes: int, events: int) -> PlanResult:
        """The plan's result: the path scored, with its wave's first-spike times and counts."""
        return grid_result(
            self.graph, self.costmap, nodes, spikes=spikes, steps=goal_time, first_spike=first, synaptic_events=events
        )


def grid_result(graph: WaypointGraph, costmap: CostMap, nodes: npt.ArrayLike, **extra: Any) -> PlanResult:
    """:func:`~spikenav.planners.base.make_result` with the path's edges found in one compiled loop
    (any graph; named for the large grid maps where the per-step Python lookups showed).
    """
    from spikenav.swp.grid._kernels import edge_ids

    ids = np.asarray(nodes, np.int64)
    edges: IntArray = np.empty(max(len(ids) - 1, 0), np.int64)
    edge_ids(graph.indptr, graph.indices, ids, edges)
    if graph.multi and len(edges):  # of parallel synapses the one whose spike arrived first
        edges = graph.path_edges(ids.tolist(), costmap.values)
    if len(edges) and edges.min() < 0:
        raise GraphError("the path takes a step along no edge")
    rc = graph.rowcol[ids]
    if "edge_length_m" in graph._cache or graph.latlon is not None:
        length = float(graph.edge_length_m[edges].sum())
    else:  # the same per-edge lengths as graph.edge_length_m (planar), without computing them for every edge
        length = float(np.linalg.norm(graph.xy[ids[1:]] - graph.xy[ids[:-1]], axis=1).sum())
    if len(ids) > 1 and extra.get("first_spike") is not None and "_refires" not in extra:
        # as make_result: the wave's re-fires (paper's beta) are counted from the same delays on first read
        extra.setdefault(
            "_refire_args",
            (
                graph.indptr,
                graph.indices,
                costmap.delays,
                int(ids[0]),
                int(extra.get("steps", 0)),
                dynamics.DEFAULT_BETA,
            ),
        )
    return PlanResult(
        nodes=ids.tolist(),
        path=list(map(tuple, rc.tolist())),
        delay_cost=int(costmap.delays[edges].sum()),
        normalized_cost=float(costmap.values[edges].sum()),
        length_m=length,
        planner="swp",
        **extra,
    )
