"""The Spiking Wavefront Planner as a :class:`~spikenav.planners.base.Planner`."""

from __future__ import annotations

import numpy as np

from ..errors import NoPathError
from ..swp import dynamics, neurocost, readout as readouts
from ..swp import engine as swp_engine
from .base import PlannerError, PlanResult, make_result, register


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
    engine : {"event", "reference"}
        The numba event engine, or the literal time-stepped Eqs. 1-4 (slow; for checking).
    beta : int
        Recovery value after a spike (reference engine only; it cannot change first spikes).
    """

    name = "swp"

    def __init__(self, graph, costmap, readout: str = "causal", engine: str = "event", beta: int = dynamics.DEFAULT_BETA):
        if readout not in readouts.READOUTS:
            raise PlannerError(f"unknown readout {readout!r}; choose causal or legacy")
        if engine not in ("event", "reference"):
            raise PlannerError(f"unknown SWP engine {engine!r}; choose event or reference")
        self.graph, self.costmap, self.readout, self.engine, self.beta = graph, costmap, readout, engine, beta
        self._indptr = graph.indptr
        self._indices = graph.indices
        self._delays = np.ascontiguousarray(costmap.delays, dtype=np.int64)
        self._elen = np.ascontiguousarray(graph.edge_length_m, dtype=np.float64)
        # The event engine: one prepared query object (checked, compact arrays and work space),
        # so that a causal plan is a single compiled call (wave + trace).
        self._pq = swp_engine.PathQuery(self._indptr, self._indices, self._delays, self._elen) if engine == "event" else None
        self._ws = self._pq.workspace if self._pq is not None else None

    def spike_wave(self, start: int, goal: int):
        """Run the wave; returns ``(first_spike, goal_time, spikes, parent_or_None)``."""
        if start == goal:
            t = np.full(self.graph.n_nodes, -1, np.int64)
            t[start] = 0
            return t, 0, 1, None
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
        if self._pq is not None and self.readout == "causal" and start != goal:
            try:
                return self._pq(start, goal)  # one compiled call: wave until the goal fires + causal trace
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
        first, goal_time, spikes, parent = self.spike_wave(start, goal)
        nodes = self._read(first, parent, start, goal)
        # Synaptic events of the fire-once wave (swp.neurocost), from the first-spike times.
        _, events = neurocost.wavefront_counts(self.graph.edge_src, self._delays, first, goal_time)
        return make_result(self.graph, self.costmap, nodes, "swp", spikes=spikes, steps=goal_time, first_spike=first.copy(),
                           synaptic_events=events)
