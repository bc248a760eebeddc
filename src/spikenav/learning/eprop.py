"""E-prop delay learning: eligibility traces (Eq. 6) and the delay update (Eq. 5).

Eligibility. A neuron's trace is set to 1 when it spikes and decays by ``e / tau`` per step
until the goal fires (``tau = 25``), so at the goal's time ``T``::

    e_i = (1 - 1/tau) ** (T - t_i)        for neurons that fired (first spike t_i <= T)
    e_i = 0                               otherwise

Update. For each waypoint ``i`` the robot entered along the driven path, in order, and each
layer with a measurement ``m`` there, every delay *into* ``i`` (from each neighbour ``j``)
moves toward the measured cost::

    D_ji <- D_ji + delta * e_i * (m - D_ji)      (delta = 0.5)

A layer without a measurement for that step (NaN) is left as it is; so is one whose
measurement is infinite (a broken reading is no measurement), so nothing non-finite ever
reaches a delay. A timeout sets the ``blocked`` layer into the waypoint that could not be
reached to 10. Results are clamped to [1, 10] and stay finite whatever the measurements; a
non-finite eligibility or learning rate is refused with :class:`EpropError`.

The paper writes the delay as ``D_ij`` with ``i`` the neuron at the measured location; our
edges are directed source -> target, so the delays updated are those of edges ``j -> i``.

Whose trace (``trace=``, docs/modelling.md "E-prop: whose eligibility trace"):

* ``"text"`` (default): the entered neuron's own trace ``e_i`` for every delay into ``i``, as
  above; a timeout sets ``blocked`` into the waypoint to 10;
* ``"released"``: the authors' released code, which uses the trace of the *incoming
  neighbour* ``j`` of each delay, so each delay into ``i`` moves by its own amount::

      D_ji <- D_ji + delta * e_j * (m - D_ji)

  (a neighbour that did not fire before the goal has ``e_j = 0``: its delay stays); a
  timeout moves ``blocked`` into the waypoint toward 10 by ``delta * e_i`` (not to 10). This
  reproduces the released networks exactly: ``adaptive/trial1.pkl`` from ``fixed_wgts.pkl``
  and ``trial2.pkl`` from ``trial1.pkl``, edge by edge (``tests/test_eprop_released.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.core.errors import SpikenavError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import COST_MAX, COST_MIN, CostLayers


class EpropError(SpikenavError, ValueError):
    """An update was asked with a non-finite eligibility or learning rate, or a bad waypoint."""


TAU = 25.0
DELTA = 0.5
#: Whose eligibility trace moves a delay ``j -> i``: the entered neuron's (the paper's text)
#: or the incoming neighbour's (the authors' released code).
TRACES = ("text", "released")


def eligibility(first_spike: npt.ArrayLike, goal_time: int, tau: float = TAU) -> npt.NDArray[np.float64]:
    """Eligibility of every neuron when the goal fires at ``goal_time`` (Eq. 6).

    Parameters
    ----------
    first_spike : int array
        Each neuron's first-spike step (-1: never fired), as an SWP plan's ``first_spike``.
    goal_time : int
        The goal's first-spike step (the plan's ``steps``).
    tau : float
        The trace's time constant.

    Returns
    -------
    ndarray of float64
        ``(1 - 1/tau) ** (goal_time - t_i)`` for neurons that fired by ``goal_time``, else 0.

    Raises
    ------
    ValueError
        A non-positive ``tau``.

    Examples
    --------
    >>> from spikenav.learning import eligibility
    >>> eligibility([0, 2, -1, 5], goal_time=2, tau=2.0)
    array([0.25, 1.  , 0.  , 0.  ])
    """
    if not tau > 0:
        raise ValueError("tau must be positive")
    t = np.asarray(first_spike, dtype=np.int64)
    fired = (t >= 0) & (t <= goal_time)
    e = np.zeros(t.shape, dtype=np.float64)
    e[fired] = (1.0 - 1.0 / tau) ** (goal_time - t[fired])
    return e


#: Codes :func:`_update` returns before changing anything when its inputs are unusable.
_OK, _BAD_ELIGIBILITY, _BAD_NODE = 0, 1, 2


@njit(cache=True)
def _update(
    values: npt.NDArray[np.float64],
    in_indptr: npt.NDArray[np.int64],
    in_edges: npt.NDArray[np.int64],
    edge_src: npt.NDArray[np.int64],
    nodes: npt.NDArray[np.int64],
    measured: npt.NDArray[np.float64],
    elig: npt.NDArray[np.float64],
    delta: float,
    lo: float,
    hi: float,
    released: bool,
) -> int:
    # Checks first, all of them, so a refused update changes nothing; compiled, because the
    # same checks in numpy cost more than the update itself.
    for i in range(elig.shape[0]):
        if not (np.isfinite(elig[i]) and elig[i] >= 0.0):
            return _BAD_ELIGIBILITY
    n = in_indptr.shape[0] - 1
    for k in range(nodes.shape[0]):
        if nodes[k] < 0 or nodes[k] >= n:
            return _BAD_NODE
    for k in range(nodes.shape[0]):
        i = nodes[k]
        rate = delta * elig[i]
        for layer in range(values.shape[0]):
            m = measured[k, layer]
            if not np.isfinite(m):  # no measurement, or a broken one: leave the layer
                continue
            m = min(max(m, lo), hi)  # readings are clamped to the cost range first
            for p in range(in_indptr[i], in_indptr[i + 1]):
                e = in_edges[p]
                if released:  # the incoming neighbour's trace (the authors' released code)
                    rate = delta * elig[edge_src[e]]
                d = values[layer, e] + rate * (m - values[layer, e])
                values[layer, e] = min(max(d, lo), hi)
    return _OK


def _measured(layers: CostLayers, measurements: Mapping[str, npt.ArrayLike], n: int) -> npt.NDArray[np.float64]:
    """(n, layers) measurements per entered waypoint, NaN where a layer was not measured."""
    measured = np.full((n, len(layers.names)), np.nan)
    for name, vals in measurements.items():
        vals = np.asarray(vals, dtype=np.float64).reshape(-1)
        if vals.shape != (n,):
            raise ValueError(f"layer {name!r}: one measurement per entered waypoint expected")
        measured[:, layers.index(name)] = vals
    return measured


def _block_timeout(layers: CostLayers, graph: WaypointGraph, node: int, rate: float, released: bool) -> None:
    """``blocked`` into the waypoint not reached: to 10, or (released) toward 10 at ``rate``."""
    into = graph.in_edges[graph.in_indptr[node] : graph.in_indptr[node + 1]]
    b = layers["blocked"]
    if released:  # toward 10 at the timed-out waypoint's own rate, as the released networks show
        layers.set("blocked", into, np.clip(b[into] + rate * (COST_MAX - b[into]), COST_MIN, COST_MAX))
    else:
        layers.set("blocked", into, COST_MAX)


def update(
    layers: CostLayers,
    graph: WaypointGraph,
    entered: npt.ArrayLike,
    measurements: Mapping[str, npt.ArrayLike],
    elig: npt.ArrayLike,
    delta: float = DELTA,
    timeout_node: int | None = None,
    trace: str = "text",
) -> None:
    """Apply Eq. 5 in place for a driven trial.

    Parameters
    ----------
    layers : CostLayers
        Updated in place.
    graph : WaypointGraph
    entered : node ids of the waypoints entered, in driving order (the start excluded).
    measurements : layer name -> cost in [1, 10] per entered waypoint (NaN = not measured).
        Layers not named are not measured this trial.
    elig : eligibility per neuron (:func:`eligibility`).
    delta : learning rate.
    timeout_node : waypoint the robot failed to reach; ``blocked`` into it becomes 10
        (``trace="text"``) or moves toward 10 by ``delta * e_timeout`` (``"released"``).
    trace : ``"text"`` (the entered neuron's trace ``e_i`` for every delay into ``i``) or
        ``"released"`` (the incoming neighbour's ``e_j`` for the delay ``j -> i``).

    Raises
    ------
    EpropError
        Non-finite or negative ``delta`` or eligibility, a waypoint outside the graph, or an
        unknown ``trace``.
    ValueError
        A measurement array of the wrong length.
    """
    nodes = np.ascontiguousarray(entered, dtype=np.int64)
    elig = np.ascontiguousarray(elig, dtype=np.float64)
    delta = float(delta)
    if trace not in TRACES:
        raise EpropError(f"unknown eligibility trace {trace!r}; choose one of {', '.join(TRACES)}")
    if not (math.isfinite(delta) and delta >= 0):
        raise EpropError(f"learning rate delta must be finite and >= 0, got {delta!r}")
    if elig.shape != (graph.n_nodes,):
        raise EpropError("eligibility must be one finite, non-negative value per neuron")
    if timeout_node is not None and not 0 <= int(timeout_node) < graph.n_nodes:
        raise EpropError(f"timeout waypoint {timeout_node!r} is not a node of the graph")
    measured = _measured(layers, measurements, len(nodes))
    released = trace == "released"
    with layers.edit() as values:
        code = _update(
            values,
            graph.in_indptr,
            graph.in_edges,
            np.ascontiguousarray(graph.edge_src, dtype=np.int64),
            nodes,
            measured,
            elig,
            delta,
            COST_MIN,
            COST_MAX,
            released,
        )
    if code == _BAD_ELIGIBILITY:
        raise EpropError("eligibility must be one finite, non-negative value per neuron")
    if code == _BAD_NODE:
        raise EpropError("an entered waypoint is not a node of the graph")
    if timeout_node is not None:
        _block_timeout(layers, graph, int(timeout_node), float(delta * elig[int(timeout_node)]), released)
