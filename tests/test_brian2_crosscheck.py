"""Cross-check against Brian2, an independent SNN simulator.

Mapping. Each waypoint is a Brian2 neuron with ``v >= 1`` as threshold; a synapse adds 1 to
``v`` of its target. Brian2 delivers a spike with synaptic delay ``k * dt`` in the synapses
slot of step ``n + k`` and the target crosses threshold in the next step's threshold slot, so
one step is added per synapse. Our convention is "a spike crossing delay D arrives D steps
later", hence the Brian2 delay is ``(D - 1) * dt``. The reset (``v = -1e9``) keeps every
neuron to its first spike: the wavefront, which is what both simulators are compared on.
"""

from __future__ import annotations

import numpy as np
import pytest

brian2 = pytest.importorskip("brian2")

from spikenav.graph import WaypointGraph  # noqa: E402
from spikenav.swp import dynamics, engine  # noqa: E402


def brian2_first_spikes(g: WaypointGraph, delays: np.ndarray, source: int, steps: int) -> np.ndarray:
    from brian2 import NeuronGroup, Network, SpikeMonitor, Synapses, defaultclock, ms, prefs, start_scope

    start_scope()
    prefs.codegen.target = "numpy"  # no compiler needed, deterministic
    defaultclock.dt = 1 * ms
    neurons = NeuronGroup(g.n_nodes, "v : 1", threshold="v >= 1", reset="v = -1e9", method="exact")
    neurons.v = 0
    neurons.v[source] = 1
    syn = Synapses(neurons, neurons, on_pre="v_post += 1")
    syn.connect(i=g.edge_src.astype(int), j=g.indices.astype(int))
    syn.delay = (delays - 1) * ms
    mon = SpikeMonitor(neurons)
    net = Network(neurons, syn, mon)
    net.run((steps + 1) * ms)
    first = np.full(g.n_nodes, -1, dtype=np.int64)
    for i, t in zip(np.asarray(mon.i), np.asarray(mon.t / ms)):
        if first[i] < 0:
            first[i] = int(round(t))
    return first


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_brian2_first_spike_times_match(seed):
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(4, 8)), int(rng.integers(4, 8))
    removed = [(r, c) for r in range(rows) for c in range(cols) if rng.random() < 0.1]
    g = WaypointGraph.grid(rows, cols, 5.0, removed=removed)
    d = rng.integers(1, 11, g.n_edges).astype(np.int64)
    src = int(rng.integers(g.n_nodes))
    ours, _ = engine.full_wave(g.indptr, g.indices, d, src)
    ref = dynamics.simulate(g.indptr, g.indices, d, src).first_spike
    horizon = int(ours.max()) + 2
    theirs = brian2_first_spikes(g, d, src, horizon)
    np.testing.assert_array_equal(ours, theirs)
    np.testing.assert_array_equal(ref, theirs)
