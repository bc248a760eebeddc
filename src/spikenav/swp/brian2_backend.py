"""The SWP simulated by Brian2, an independent spiking-network simulator.

Mapping (numpy code generation, so no compiler is needed and runs are deterministic):

* one Brian2 neuron per waypoint, ``v : 1``, threshold ``v >= 1``; the start neuron starts at
  ``v = 1`` and fires at step 0;
* one synapse per edge, ``on_pre: v_post += 1`` (the paper's unit weight);
* delays: Brian2 delivers a spike with synaptic delay ``k * dt`` in the synapses slot of step
  ``t + k`` and the target crosses threshold in the next step's threshold slot, one step later.
  The SWP convention is "a spike fired at ``t`` across delay ``D`` fires a resting target at
  ``t + D``", so the Brian2 delay is ``(D - 1) * dt``, and a delivery at Brian2 step ``s`` is an
  SWP arrival at step ``s + 1``;
* reset ``v = -1e9``: the fire-once network of :mod:`spikenav.swp.neurocost` (no plan brings a
  neuron a billion inputs);
* the run stops once the goal has fired (a network operation checks after each step).

Counts are measured in Brian2: spikes by a ``SpikeMonitor``, synaptic events by a per-synapse
counter incremented in ``on_pre`` together with the delivery time.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np

from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.swp._types import I64Array, IntArray
from spikenav.swp.wave import Wave


class Brian2MissingError(SpikenavError, ImportError):
    """The Brian2 backend was requested but brian2 is not installed."""


def require_brian2() -> ModuleType:
    """Import :mod:`brian2`, or raise :class:`Brian2MissingError` with the install hint."""
    try:
        import brian2
    except ImportError:
        raise Brian2MissingError("the brian2 backend needs Brian2: pip install spikenav[brian2]") from None
    module: ModuleType = brian2
    return module


def brian2_wave(
    indptr: IntArray, indices: IntArray, delays: IntArray, source: int, goal: int, max_steps: int | None = None
) -> Wave:
    """Run the fire-once SWP in Brian2 from ``source`` until ``goal`` fires.

    Parameters
    ----------
    indptr, indices : int arrays
        CSR adjacency (edge ``e`` goes from its CSR row to ``indices[e]``).
    delays : int array
        Per-edge delays in steps (>= 1).
    source, goal : int
        Start and goal neuron.
    max_steps : int, optional
        Safety bound on simulated steps; default ``(n - 1) * max(delays) + 1``, which bounds
        any first-spike time.

    Returns
    -------
    Wave

    Raises
    ------
    Brian2MissingError
        If brian2 is not installed.
    NoPathError
        If the goal does not fire within ``max_steps``.
    """
    require_brian2()
    from brian2 import ms

    indptr = np.asarray(indptr, np.int64)
    indices = np.asarray(indices, np.int64)
    delays = np.asarray(delays, np.int64)
    n = len(indptr) - 1
    source, goal = int(source), int(goal)
    if max_steps is None:
        max_steps = (n - 1) * (int(delays.max()) if len(delays) else 1) + 1
    net, mon, syn = _network(indptr, indices, delays, source, goal)
    net.run((int(max_steps) + 1) * ms)
    if mon.count[goal] == 0:
        raise NoPathError(f"no spike reached neuron {goal} from neuron {source} within {max_steps} steps")
    return _read_wave(mon, syn, n, goal)


def _network(indptr: I64Array, indices: I64Array, delays: I64Array, source: int, goal: int) -> tuple[Any, Any, Any]:
    """The fire-once network, its spike monitor and synapses (None without edges); it stops when the goal fires."""
    from brian2 import Clock, Network, NeuronGroup, SpikeMonitor, Synapses, ms, network_operation, prefs

    prefs.codegen.target = "numpy"  # no compiler needed, deterministic
    n = len(indptr) - 1
    clock = Clock(dt=1 * ms)
    neurons = NeuronGroup(
        n, "v : 1", threshold="v >= 1", reset="v = -1e9", method="exact", clock=clock, name="swp_neurons"
    )
    neurons.v = 0
    neurons.v[source] = 1
    objects = [neurons]
    syn = None
    if len(indices):
        syn = Synapses(
            neurons,
            neurons,
            model="delivered : 1\nt_delivered : second",
            on_pre="v_post += 1\ndelivered += 1\nt_delivered = t",
            clock=clock,
            name="swp_synapses",
        )
        syn.connect(i=np.repeat(np.arange(n), np.diff(indptr)), j=indices)
        syn.delay = (delays - 1) * ms
        syn.t_delivered = -1 * ms
        objects.append(syn)
    mon = SpikeMonitor(neurons, name="swp_spikes")
    objects.append(mon)
    net = Network(*objects)

    def stop_at_goal() -> None:
        if mon.count[goal] > 0:
            net.stop()

    net.add(network_operation(clock=clock, when="end")(stop_at_goal))
    return net, mon, syn


def _read_wave(mon: Any, syn: Any, n: int, goal: int) -> Wave:
    """First-spike times up to the goal's, spikes and synaptic events, from the monitors."""
    from brian2 import ms

    steps = np.rint(np.asarray(mon.t / ms)).astype(np.int64)
    who = np.asarray(mon.i, np.int64)
    first = np.full(n, -1, np.int64)
    for i, t in zip(who[::-1], steps[::-1]):  # reversed, so the earliest spike of each neuron is written last
        first[i] = t
    goal_time = int(first[goal])
    spikes = int(np.count_nonzero(steps <= goal_time))
    first[first > goal_time] = -1
    events = 0
    if syn is not None:
        delivered = np.asarray(syn.delivered, np.int64)
        if delivered.max(initial=0) > 1:
            raise SpikenavError("a Brian2 synapse delivered twice: the network did not stay fire-once")
        arrival = np.rint(np.asarray(syn.t_delivered / ms)).astype(np.int64) + 1  # SWP step of the arrival
        events = int(np.count_nonzero((delivered > 0) & (arrival <= goal_time)))
    return Wave(first, goal_time, spikes, events)
