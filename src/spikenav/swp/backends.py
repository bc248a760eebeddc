"""SWP simulation backends: one wave, three independent simulators, the same answer.

* ``"engine"`` (default): the event-driven numba engine (:mod:`spikenav.swp.event.engine`);
* ``"reference"``: Eqs. 1-4 stepped literally (:func:`spikenav.swp.dynamics.simulate`), with
  ``beta`` = :data:`FIRE_ONCE_BETA` so that the network is the fire-once SWP whose cost is
  counted (:mod:`spikenav.swp.neurocost`); first-spike times do not depend on ``beta``;
* ``"brian2"``: Brian2 with numpy code generation (:mod:`spikenav.swp.brian2_backend`).

Each returns a :class:`Wave`: first-spike times up to the goal's step, the goal's step, and the
counts ``spikes_emitted`` and ``synaptic_events``. The engine's counts are derived from its
first-spike times (:func:`~spikenav.swp.neurocost.wavefront_counts`); the reference and Brian2
count spikes and deliveries while they simulate. :func:`plan` turns a wave into the
:class:`~spikenav.planners.base.PlanResult` every planner returns, with the same readouts.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from spikenav.core.errors import NoPathError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.swp import (
    BACKENDS,
    dynamics,
    neurocost,
)
from spikenav.swp import readout as readouts
from spikenav.swp._types import I64Array, IntArray
from spikenav.swp.event import engine as swp_engine
from spikenav.swp.wave import Wave

if TYPE_CHECKING:
    from spikenav.planners.base import PlanResult

#: Recovery value of the fire-once network: far below any input count a plan can bring
#: (u recovers by 1 per step, so a neuron stays refractory for 2**40 steps).
FIRE_ONCE_BETA = -(1 << 40)


def check_backend(backend: str) -> str:
    """Return ``backend`` if it is known, else raise :class:`~spikenav.planners.base.PlannerError`."""
    from spikenav.planners.base import PlannerError

    if backend not in BACKENDS:
        raise PlannerError(f"unknown SWP backend {backend!r}; choose from {', '.join(BACKENDS)}")
    return backend


def run_wave(backend: str, indptr: IntArray, indices: IntArray, delays: IntArray, source: int, goal: int) -> Wave:
    """Spread the wave from ``source`` until ``goal`` fires on the chosen backend.

    Parameters
    ----------
    backend : {"engine", "reference", "brian2"}
    indptr, indices : int arrays
        CSR adjacency.
    delays : int array
        Per-edge delays (steps, >= 1).
    source, goal : int
        Neuron ids.

    Returns
    -------
    Wave

    Raises
    ------
    PlannerError
        On an unknown backend.
    NoPathError
        If the goal cannot fire.
    Brian2MissingError
        For ``"brian2"`` without brian2 installed.
    """
    check_backend(backend)
    indptr = np.ascontiguousarray(indptr, np.int64)
    indices = np.ascontiguousarray(indices, np.int64)
    delays = np.ascontiguousarray(delays, np.int64)
    source, goal = int(source), int(goal)
    n = len(indptr) - 1
    if source == goal:
        first = np.full(n, -1, np.int64)
        first[source] = 0
        return Wave(first, 0, 1, 0)
    if backend == "engine":
        goal_time, _, ws = swp_engine.query(indptr, indices, delays, np.zeros(0), source, goal)
        if goal_time < 0:
            raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
        first = ws.t_first.copy()
        spikes, events = neurocost.wavefront_counts(np.repeat(np.arange(n), np.diff(indptr)), delays, first, goal_time)
        return Wave(first, goal_time, spikes, events, ws.parent.copy())
    if backend == "reference":
        table = dynamics.simulate(indptr, indices, delays, source, goal, beta=FIRE_ONCE_BETA)
        return Wave(table.first_spike, table.goal_time, table.n_spikes, table.synaptic_events)
    from spikenav.swp.brian2_backend import brian2_wave

    return brian2_wave(indptr, indices, delays, source, goal)


def read_path(
    graph: WaypointGraph, delays: IntArray, wave: Wave, start: int, goal: int, readout: str = "causal"
) -> I64Array:
    """Node path from a wave's first-spike times with the chosen readout (:mod:`spikenav.swp.readout`).

    The causal readout's causes are recomputed from first-spike times and edge lengths
    (:func:`~spikenav.swp.readout.causal_parents`), so every backend is read out the same way.
    """
    if start == goal:
        return np.array([start], np.int64)
    if readout == "legacy":
        return readouts.legacy_path(graph.indptr, graph.indices, graph.rowcol, wave.first_spike, start, goal)
    parent, _ = readouts.causal_parents(
        graph.indptr,
        graph.indices,
        np.asarray(delays, np.int64),
        np.asarray(graph.edge_length_m, np.float64),
        wave.first_spike,
        start,
    )
    return readouts.trace_parents(parent, start, goal)


def plan(
    graph: WaypointGraph, costmap: CostMap, start: int, goal: int, backend: str = "engine", readout: str = "causal"
) -> PlanResult:
    """Plan ``start -> goal`` with the SWP simulated on ``backend``.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Its integer ``delays`` are the synaptic delays.
    start, goal : int
        Node ids.
    backend : {"engine", "reference", "brian2"}
    readout : {"causal", "legacy"}

    Returns
    -------
    PlanResult
        ``planner="swp"``, with ``spikes`` (first spikes of the fire-once wave), ``refires``
        (re-fires of the paper's dynamics, beta = -10: measured by the reference, which steps
        them; counted by :func:`~spikenav.swp.dynamics.count_refires` on the fire-once
        backends), ``synaptic_events``, ``steps`` (the goal's first-spike step) and
        ``first_spike``. All of them are the same on every backend.

    Raises
    ------
    PlannerError
        On an unknown backend or readout.
    NoPathError
        If the goal is unreachable.
    """
    from spikenav.planners.base import PlannerError, make_result

    if readout not in readouts.READOUTS:
        raise PlannerError(f"unknown readout {readout!r}; choose causal or legacy")
    try:
        wave = run_wave(backend, graph.indptr, graph.indices, costmap.delays, start, goal)
    except NoPathError:
        raise NoPathError(f"no path from {graph.cell(start)} to {graph.cell(goal)}") from None
    nodes = read_path(graph, costmap.delays, wave, start, goal, readout)
    extra: dict[str, Any] = {}
    if start != goal:
        if backend == "reference":  # step the paper's dynamics (beta = -10) too: re-fires measured
            table = dynamics.simulate(
                graph.indptr,
                graph.indices,
                np.asarray(costmap.delays, np.int64),
                start,
                goal,
                beta=dynamics.DEFAULT_BETA,
            )
            extra["_refires"] = table.n_spikes - int(
                np.count_nonzero((table.first_spike >= 0) & (table.first_spike <= table.goal_time))
            )
        else:
            extra["_refire_args"] = (
                graph.indptr,
                graph.indices,
                np.asarray(costmap.delays, np.int64),
                start,
                wave.goal_time,
                dynamics.DEFAULT_BETA,
            )
    return make_result(
        graph,
        costmap,
        nodes.tolist(),
        "swp",
        spikes=wave.spikes_emitted,
        synaptic_events=wave.synaptic_events,
        steps=wave.goal_time,
        first_spike=wave.first_spike,
        **extra,
    )
