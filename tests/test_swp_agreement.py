"""Reference dynamics, event engine and scipy's Dijkstra agree on every first-spike time."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from spikenav.core.errors import NoPathError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap, rescale, to_delays
from spikenav.planners.swp import SWPPlanner
from spikenav.swp import dynamics, readout
from spikenav.swp.event import engine


@st.composite
def random_maps(draw, max_side=7, max_delay=10):
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(2, max_side))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    removed = [(r, c) for r in range(rows) for c in range(cols) if rng.random() < 0.15]
    if len(removed) >= rows * cols - 1:
        removed = removed[:-2]
    g = WaypointGraph.grid(rows, cols, 5.0, removed=removed)
    # Asymmetric delays: D_ij need not equal D_ji.
    d = rng.integers(1, draw(st.integers(1, max_delay)) + 1, size=g.n_edges)
    src = int(rng.integers(g.n_nodes))
    return g, d.astype(np.int64), src


def scipy_times(g, d, src):
    dist = dijkstra(g.to_csr_matrix(d), indices=src)
    return np.where(np.isfinite(dist), dist, -1).astype(np.int64)


@settings(max_examples=150, deadline=None)
@given(random_maps())
def test_full_wave_first_spikes_equal_dijkstra(case):
    g, d, src = case
    expected = scipy_times(g, d, src)
    t_event, _ = engine.full_wave(g.indptr, g.indices, d, src)
    np.testing.assert_array_equal(t_event, expected)
    table = dynamics.simulate(g.indptr, g.indices, d, src)
    np.testing.assert_array_equal(table.first_spike, expected)


@settings(max_examples=150, deadline=None)
@given(random_maps(), st.data())
def test_query_agrees_and_causal_path_is_optimal(case, data):
    g, d, src = case
    goal = data.draw(st.integers(0, g.n_nodes - 1))
    expected = scipy_times(g, d, src)
    values = d.astype(float)
    planner = SWPPlanner(g, CostMap(values, d, ("x",)), readout="causal")
    ref = SWPPlanner(g, CostMap(values.copy(), d.copy(), ("x",)), readout="causal", engine="reference")
    if expected[goal] < 0:
        with pytest.raises(NoPathError):
            planner.plan(src, goal)
        with pytest.raises(NoPathError):
            ref.plan(src, goal)
        return
    res = planner.plan(src, goal)
    res_ref = ref.plan(src, goal)
    assert res.steps == expected[goal] == res_ref.steps
    assert res.delay_cost == expected[goal]
    assert res.nodes[0] == src and res.nodes[-1] == goal
    # Same spike set up to the goal's step; same path from both engines.
    fired = expected <= expected[goal]
    fired &= expected >= 0
    np.testing.assert_array_equal(res.first_spike >= 0, fired)
    np.testing.assert_array_equal(res.first_spike[fired], expected[fired])
    np.testing.assert_array_equal(res_ref.first_spike[fired], expected[fired])
    assert res.nodes == res_ref.nodes
    assert res.spikes == int(fired.sum())


@settings(max_examples=60, deadline=None)
@given(random_maps(max_side=6))
def test_causal_tie_break_is_shortest_among_least_delay(case):
    """Among least-delay paths, the causal readout returns one of least metres (networkx check)."""
    import networkx as nx

    g, d, src = case
    expected = scipy_times(g, d, src)
    t, parent = engine.full_wave(g.indptr, g.indices, d, src, elen=g.edge_length_m)
    # Lexicographic (delay, length) optimum by Dijkstra on a combined weight.
    G = nx.DiGraph()
    for e, (a, b) in enumerate(zip(g.edge_src, g.indices)):
        G.add_edge(int(a), int(b), w=float(d[e]) * 1e6 + float(g.edge_length_m[e]))
    lengths = nx.single_source_dijkstra_path_length(G, src, weight="w") if src in G else {src: 0.0}
    for goal in np.flatnonzero(expected > 0):
        p = readout.trace_parents(parent, src, goal)
        e = g.path_edges(p)
        assert d[e].sum() == expected[goal]
        assert g.edge_length_m[e].sum() == pytest.approx(lengths[int(goal)] - 1e6 * expected[goal], abs=1e-6)
    # The reference readout from first-spike times gives the same causes.
    p2, _ = readout.causal_parents(g.indptr, g.indices, d, g.edge_length_m, t, src)
    np.testing.assert_array_equal(p2, parent)


def test_batch_equals_single_waves():
    rng = np.random.default_rng(3)
    g = WaypointGraph.grid(9, 8, 5.0, removed=[(4, 4), (4, 5), (2, 2)])
    d = rng.integers(1, 11, g.n_edges)
    sources = np.arange(g.n_nodes)
    T, P = engine.batch_waves(g.indptr, g.indices, d, sources, g.edge_length_m)
    for s in sources:
        t, p = engine.full_wave(g.indptr, g.indices, d, s, elen=g.edge_length_m)
        np.testing.assert_array_equal(T[s], t)
        np.testing.assert_array_equal(P[s], p)


def test_no_path_is_detected_at_once():
    # Two islands: the reference must raise instead of looping (the released code hangs).
    g = WaypointGraph.grid(1, 5, 5.0, removed=[(0, 2)])
    d = np.full(g.n_edges, 10)
    with pytest.raises(NoPathError):
        dynamics.simulate(g.indptr, g.indices, d, 0, g.node((0, 4)))
    goal_time, _, _ = engine.query(g.indptr, g.indices, d, g.edge_length_m, 0, g.node((0, 4)))
    assert goal_time == -1


def test_refiring_when_round_trip_exceeds_beta():
    """With D_ij + D_ji >= 11 > |beta| the echo re-fires the start; first spikes are unchanged."""
    g = WaypointGraph.grid(1, 3, 5.0)
    d = np.full(g.n_edges, 6)  # round trip 12
    table = dynamics.simulate(g.indptr, g.indices, d, 0, 2)
    assert table.goal_time == 12
    starts = table.times[table.neurons == 0]
    assert list(starts) == [0, 12]  # the echo from neuron 1 arrives at 12 and re-fires neuron 0
    np.testing.assert_array_equal(table.first_spike, [0, 6, 12])
    # Short round trips (<= |beta|) never re-fire.
    d = np.full(g.n_edges, 5)
    table = dynamics.simulate(g.indptr, g.indices, d, 0, 2)
    assert np.all(np.bincount(table.neurons) == 1)


def test_delay_is_d_steps_not_d_plus_one():
    g = WaypointGraph.grid(1, 2, 5.0)
    table = dynamics.simulate(g.indptr, g.indices, np.array([3, 3]), 0, 1)
    assert table.goal_time == 3


def test_delays_round_half_to_even_like_python():
    vals = np.array([1.5, 2.5, 3.5, 9.49999, 1.0, 10.0])
    np.testing.assert_array_equal(to_delays(vals), [round(v) for v in vals])
    np.testing.assert_array_equal(to_delays(vals, 10), [round(10 * v) for v in vals])
    r = rescale(np.array([2.0, 4.0, 6.0]))
    np.testing.assert_allclose(r, [1.0, 5.5, 10.0])


def test_refire_does_not_cancel_a_spike_in_flight():
    """0 <-> 1 with delay 6 oscillates (round trip 12 > |beta|); 1 -> 2 has delay 15.

    Neuron 1 fires at 6 and again at 18 (echo via 0). Read literally, Eq. 4 would restart the
    1 -> 2 countdown at 18 and neuron 2 would first fire at 33; the spike in flight arrives
    at 6 + 15 = 21, the least delay.
    """
    g = WaypointGraph.grid(1, 3, 5.0)
    d = np.empty(g.n_edges, dtype=np.int64)
    d[g.edge_id(0, 1)] = d[g.edge_id(1, 0)] = 6
    d[g.edge_id(1, 2)] = 15
    d[g.edge_id(2, 1)] = 15
    table = dynamics.simulate(g.indptr, g.indices, d, 0, 2)
    assert table.goal_time == 21
    assert list(table.times[table.neurons == 1]) == [6, 18]
    np.testing.assert_array_equal(dynamics.simulate(g.indptr, g.indices, d, 0).first_spike, [0, 6, 21])


@settings(max_examples=80, deadline=None)
@given(random_maps(max_side=6, max_delay=40))
def test_long_delays_agree_too(case):
    """Delays above |beta| (delay resolution > 1): re-firing is common, first spikes unchanged."""
    g, d, src = case
    expected = scipy_times(g, d, src)
    np.testing.assert_array_equal(dynamics.simulate(g.indptr, g.indices, d, src).first_spike, expected)
    np.testing.assert_array_equal(engine.full_wave(g.indptr, g.indices, d, src)[0], expected)
