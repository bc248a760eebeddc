"""The Spiking Wavefront Planner as a :class:`~spikenav.planners.base.Planner`."""

from __future__ import annotations

import numpy as np

from spikenav.core.errors import NoPathError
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

    def __init__(self, graph, costmap, readout: str = "causal", engine: str = "event", beta: int = dynamics.DEFAULT_BETA):
        if readout not in readouts.READOUTS:
            raise PlannerError(f"unknown readout {readout!r}; choose causal or legacy")
        if engine not in ("event", "grid", "csr", "reference"):
            raise PlannerError(f"unknown SWP engine {engine!r}; choose event, grid, csr or reference")
        self.graph, self.costmap, self.readout, self.engine, self.beta = graph, costmap, readout, engine, beta
        self._indptr = graph.indptr
        self._indices = graph.indices
        self._delays = np.ascontiguousarray(costmap.delays, dtype=np.int64)
        self._elen_cache = None
        # The event engine: one prepared query object (checked, compact arrays and work space),
        # so that a causal plan is a single compiled call (wave + trace).
        self._grid = None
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
    def _elen(self) -> np.ndarray:
        """Edge lengths (metres), computed when first needed (the grid engine does not need them)."""
        if self._elen_cache is None:
            self._elen_cache = np.ascontiguousarray(self.graph.edge_length_m, dtype=np.float64)
        return self._elen_cache

    @property
    def query(self):
        """The prepared engine query object (:class:`GridQuery` or ``PathQuery``), None for the reference."""
        return self._grid if self._grid is not None else self._pq

    def spike_wave(self, start: int, goal: int):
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
        if self.engine == "event":
            goal_time, spikes = self._pq.wave(start, goal)
            if goal_time < 0:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}")
            ws = self._ws
            return ws.t_first, goal_time, spikes, ws.parent
        table = dynamics.simulate(self._indptr, self._indices, self._delays, start, goal, beta=self.beta)
        # spikes = first spikes on every engine; re-fires are PlanResult.refires (paper's beta)
        first = int(np.count_nonzero((table.first_spike >= 0) & (table.first_spike <= table.goal_time)))
        return table.first_spike, table.goal_time, first, None

    def plan_nodes(self, start: int, goal: int) -> np.ndarray:
        """Node path only (the fast path used by batch evaluation and benchmarks)."""
        q = self.query
        if q is not None and self.readout == "causal" and start != goal:
            try:
                return q(start, goal)  # one compiled call: wave until the goal fires + causal trace
            except NoPathError:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}") from None
        first, _, _, parent = self.spike_wave(start, goal)
        return self._read(first, parent, start, goal)

    def _read(self, first, parent, start, goal):
        if start == goal:
            return np.array([start], dtype=np.int64)
        if self.readout == "legacy":
            return readouts.legacy_path(self._indptr, self._indices, self.graph.rowcol, first, start, goal)
        if parent is None:
            parent, _ = readouts.causal_parents(self._indptr, self._indices, self._delays, self._elen, first, start)
        return readouts.trace_parents(parent, start, goal)

    def plan(self, start: int, goal: int) -> PlanResult:
        if self._grid is not None and start != goal:
            return self._plan_grid(start, goal)
        first, goal_time, spikes, parent = self.spike_wave(start, goal)
        nodes = self._read(first, parent, start, goal)
        # Synaptic events of the fire-once wave (swp.neurocost), from the first-spike times.
        _, events = neurocost.wavefront_counts(self.graph.edge_src, self._delays, first, goal_time)
        return grid_result(self.graph, self.costmap, nodes, spikes=spikes, steps=goal_time, first_spike=first.copy(),
                           synaptic_events=events)

    def _plan_grid(self, start: int, goal: int) -> PlanResult:
        """:meth:`plan` on the grid engine: one compiled call (wave, per-node times, causal path),
        counts from the kernel, scores vectorised.
        """
        gq = self._grid
        first = np.empty(self.graph.n_nodes, np.int64)
        if self.readout == "causal":
            try:
                nodes = gq(start, goal, times=first)
            except NoPathError:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}") from None
            goal_time, spikes = gq.last[1], gq.last[2]
        else:
            goal_time, spikes = gq.wave(start, goal, out=first)
            if goal_time < 0:
                raise NoPathError(f"no path from {self.graph.cell(start)} to {self.graph.cell(goal)}")
            nodes = self._read(first, None, start, goal)
        return grid_result(self.graph, self.costmap, nodes, spikes=spikes, steps=goal_time, first_spike=first,
                           synaptic_events=gq.events)


def grid_result(graph, costmap, nodes, **extra) -> PlanResult:
    """:func:`~spikenav.planners.base.make_result` with the path's edges found in one compiled loop
    (any graph; named for the large grid maps where the per-step Python lookups showed).
    """
    from spikenav.swp.grid._kernels import edge_ids

    nodes = np.asarray(nodes, np.int64)
    edges = np.empty(max(len(nodes) - 1, 0), np.int64)
    edge_ids(graph.indptr, graph.indices, nodes, edges)
    if graph.multi and len(edges):  # of parallel synapses the one whose spike arrived first
        edges = graph.path_edges(nodes.tolist(), costmap.values)
    if len(edges) and edges.min() < 0:
        from spikenav.core.graph import GraphError

        raise GraphError("the path takes a step along no edge")
    rc = graph.rowcol[nodes]
    if "edge_length_m" in graph._cache or graph.latlon is not None:
        length = float(graph.edge_length_m[edges].sum())
    else:  # the same per-edge lengths as graph.edge_length_m (planar), without computing them for every edge
        length = float(np.linalg.norm(graph.xy[nodes[1:]] - graph.xy[nodes[:-1]], axis=1).sum())
    if len(nodes) > 1 and extra.get("first_spike") is not None and "_refires" not in extra:
        # as make_result: the wave's re-fires (paper's beta) are counted from the same delays on first read
        extra.setdefault("_refire_args", (graph.indptr, graph.indices, costmap.delays, int(nodes[0]),
                                          int(extra.get("steps", 0)), dynamics.DEFAULT_BETA))
    return PlanResult(nodes=nodes.tolist(), path=list(map(tuple, rc.tolist())),
                      delay_cost=int(costmap.delays[edges].sum()), normalized_cost=float(costmap.values[edges].sum()),
                      length_m=length, planner="swp", **extra)
