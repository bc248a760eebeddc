"""The grid-native engine against the CSR engine and scipy's Dijkstra on the same integer delays."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from spikenav.core.graph import WaypointGraph
from spikenav.model import Model
from spikenav.swp.event import engine
from spikenav.swp.grid import GRID_ENGINE_MIN_NODES, GridQuery, grid_layout
from spikenav.swp.neurocost import wavefront_counts
from spikenav.swp.replan import Replanner


def _problem(rows, cols, holes, per_cell, seed, max_delay=10):
    rng = np.random.default_rng(seed)
    removed = [(r, c) for r in range(rows) for c in range(cols) if rng.random() < holes]
    if len(removed) == rows * cols:
        removed = removed[1:]
    g = WaypointGraph.grid(rows, cols, 5.0, removed=removed)
    if per_cell:
        d = rng.integers(1, max_delay + 1, g.n_nodes)[g.indices]
    else:
        d = rng.integers(1, max_delay + 1, g.n_edges)
    return g, d


def _scipy_times(g, d, s):
    ref = dijkstra(g.to_csr_matrix(d), indices=s)
    return np.where(np.isfinite(ref), ref, -1).astype(np.int64)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 9),
    cols=st.integers(1, 9),
    holes=st.sampled_from([0.0, 0.15, 0.4]),
    per_cell=st.booleans(),
    lengths=st.booleans(),
    seed=st.integers(0, 2**31),
    max_delay=st.sampled_from([1, 10, 300]),
)
def test_same_as_csr_engine_and_scipy(rows, cols, holes, per_cell, lengths, seed, max_delay):
    g, d = _problem(rows, cols, holes, per_cell, seed, max_delay)
    elen = g.edge_length_m if lengths else None
    gq = GridQuery.from_graph(g, d, elen)
    assert gq is not None
    if per_cell:
        assert len(gq.layout.dcell) > 0  # one small integer per cell
    pq = engine.PathQuery(g.indptr, g.indices, d, elen)
    rng = np.random.default_rng(seed)
    for s in rng.choice(g.n_nodes, size=min(3, g.n_nodes), replace=False):
        s = int(s)
        ref = _scipy_times(g, d, s)
        assert gq.times(s) == int((ref >= 0).sum())
        np.testing.assert_array_equal(gq.first_spike(), ref)
        assert pq.wave(s) == gq.wave(s)
        np.testing.assert_array_equal(gq.first_spike(), ref)
        np.testing.assert_array_equal(gq.parents(), pq.workspace.parent)
        for t in rng.choice(g.n_nodes, size=min(4, g.n_nodes), replace=False):
            t = int(t)
            if t == s:
                continue
            times = np.full(g.n_nodes, -7, np.int64)
            gt, spikes = gq.wave(s, t, out=times)  # per-node times written by the wave itself
            assert (gt, spikes) == pq.wave(s, t)
            np.testing.assert_array_equal(gq.first_spike(), pq.workspace.t_first)
            np.testing.assert_array_equal(times, pq.workspace.t_first)
            if gt >= 0:
                assert gt == ref[t]
                # causes read after the wave (the goal's ancestors only, per-cell delays) = the CSR engine's
                np.testing.assert_array_equal(gq.trace(s, t), pq(s, t))
                assert (spikes, gq.events) == wavefront_counts(g.edge_src, d, gq.first_spike(), gt)
                times[:] = -7
                np.testing.assert_array_equal(gq(s, t, times=times), pq(s, t))
                np.testing.assert_array_equal(times, pq.workspace.t_first)
                assert gq.last[1:] == (gt, spikes, wavefront_counts(g.edge_src, d, times, gt)[1])


def test_not_a_grid_model_falls_back():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]])
    g = WaypointGraph.from_edges([[0, 0], [0, 1], [0, 5]], xy, [0, 1, 0], [1, 2, 2], shape=(1, 6))
    assert grid_layout(g, np.ones(3, np.int64)) is None  # 0 -> 2 jumps over cells


def test_planner_uses_grid_engine_and_matches_csr():
    side = int(np.ceil(np.sqrt(GRID_ENGINE_MIN_NODES))) + 3
    m = Model.grid(side, side + 5, removed=[(r, 7) for r in range(2, side)], layers=("current",))
    rng = np.random.default_rng(0)
    m.layers["current"] = rng.uniform(1, 10, m.graph.n_nodes)[m.graph.indices]
    auto = m.planner("swp")
    csr = m.planner("swp", engine="csr")
    assert auto.engine == "grid" and csr.engine == "event"
    for s, t in [(0, m.graph.n_nodes - 1), (5, 3000), (m.graph.node((side - 1, 0)), m.graph.node((0, side + 4)))]:
        a, b = auto.plan(s, t), csr.plan(s, t)
        assert a.nodes == b.nodes and a.delay_cost == b.delay_cost and a.spikes == b.spikes
        assert a.synaptic_events == b.synaptic_events and a.length_m == pytest.approx(b.length_m)
        np.testing.assert_array_equal(a.first_spike, b.first_spike)
        assert auto.plan_nodes(s, t).tolist() == b.nodes
    legacy_a = m.planner("swp", readout="legacy").plan(0, m.graph.n_nodes - 1)
    legacy_b = m.planner("swp", readout="legacy", engine="csr").plan(0, m.graph.n_nodes - 1)
    assert legacy_a.nodes == legacy_b.nodes


def test_queue_grows_when_arrivals_improve():
    # long delays and many improvements: the block pool must grow, results stay exact
    g, d = _problem(30, 30, 0.0, False, 1, 1000)
    gq = GridQuery.from_graph(g, d)
    gq.link = np.empty(2, np.int64)
    gq.pool = np.empty(2 << 6, np.int32)
    gq._bind()
    np.testing.assert_array_equal(gq(0, g.n_nodes - 1), engine.PathQuery(g.indptr, g.indices, d)(0, g.n_nodes - 1))
    gq.times(0)
    np.testing.assert_array_equal(gq.first_spike(), _scipy_times(g, d, 0))


def test_grid_model_replans_after_a_layer_write():
    # a model re-plans after its layer is written (its cached cost map and planner are stale)
    side = int(np.ceil(np.sqrt(GRID_ENGINE_MIN_NODES)))
    m = Model.grid(side, side, layers=("current",))
    before = m.plan(0, m.graph.n_nodes - 1)
    wall = np.isin(m.graph.indices, before.nodes[1:-1])
    m.layers.set(m.layers.names[0], wall, 10.0)
    after = m.plan(0, m.graph.n_nodes - 1)
    cm = m.costmap(None)
    assert after.nodes != before.nodes
    assert after.delay_cost == int(dijkstra(m.graph.to_csr_matrix(cm.delays), indices=0)[m.graph.n_nodes - 1])


@settings(max_examples=25, deadline=None)
@given(
    rows=st.integers(1, 12), cols=st.integers(1, 12), seed=st.integers(0, 2**31), spacing=st.sampled_from([None, 1.0])
)
def test_full_grid_layout_without_tables(rows, cols, seed, spacing):
    # from_cell_costs keeps no node <-> cell tables; the same answers as the layout read from a graph and the CSR engine
    from spikenav.swp.grid import GridLayout

    rng = np.random.default_rng(seed)
    cost = rng.integers(1, 11, (rows, cols))
    full = GridQuery(GridLayout.from_cell_costs(cost, spacing))
    assert full.layout.full and full.layout._cells is None and len(full.layout.deg) == full.layout.n_cells
    g = WaypointGraph.grid(rows, cols, 1.0)
    d = cost.reshape(-1)[g.indices]
    elen = None if spacing is None else g.edge_length_m
    pq = engine.PathQuery(g.indptr, g.indices, d, elen)
    for s in rng.choice(g.n_nodes, size=min(3, g.n_nodes), replace=False):
        s = int(s)
        assert full.times(s) == g.n_nodes
        np.testing.assert_array_equal(full.first_spike(), _scipy_times(g, d, s))
        assert full.events == wavefront_counts(g.edge_src, d, full.first_spike(), int(full.first_spike().max()))[1]
        for t in rng.choice(g.n_nodes, size=min(3, g.n_nodes), replace=False):
            t = int(t)
            if t == s:
                continue
            path = full(s, t)
            gt, spikes = pq.wave(s, t)
            counts = wavefront_counts(g.edge_src, d, pq.workspace.t_first, gt)
            assert (full.last[1], full.last[2], full.events) == (gt, spikes, counts[1])
            np.testing.assert_array_equal(path, pq(s, t))


@pytest.mark.parametrize("readout", ["causal", "legacy"])
def test_imported_map_plans_on_grid_engine_like_csr(tmp_path, readout):
    # a non-square occupancy map with walls, an occupied blob and unknown cells (holes in the grid),
    # large enough for Model.plan to take the grid engine: every field as the CSR engine's, and least cost
    from PIL import Image

    from spikenav.model import model_from_map

    rng = np.random.default_rng(3)
    img = rng.integers(150, 256, (67, 91)).astype(np.uint8)
    img[20, :70] = 0
    img[5:60, 50] = 0
    img[40:52, 10:30] = 205  # unknown (trinary): removed with --unknown blocked
    Image.fromarray(img, "L").save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nmode: scale\nresolution: 0.1\norigin: [3.0, -2.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    m = model_from_map(tmp_path / "m.yaml", costs="cell")  # one delay per cell (metric delays differ by step)
    g = m.graph
    assert g.n_nodes >= GRID_ENGINE_MIN_NODES and g.n_nodes < 67 * 91
    auto, csr = m.planner("swp", readout=readout), m.planner("swp", readout=readout, engine="csr")
    assert auto.engine == "grid" and not auto.query.layout.full and auto.query.per_cell
    cm = m.costmap(None)
    for a, b in [((0, 0), (66, 90)), ((66, 0), (0, 90)), ((30, 45), (10, 60))]:
        s, t = g.node(a), g.node(b)
        x, y = auto.plan(s, t), csr.plan(s, t)
        assert x.nodes == y.nodes and x.delay_cost == y.delay_cost and x.spikes == y.spikes and x.steps == y.steps
        assert x.synaptic_events == y.synaptic_events and x.normalized_cost == pytest.approx(y.normalized_cost)
        assert x.length_m == pytest.approx(y.length_m)
        np.testing.assert_array_equal(x.first_spike, y.first_spike)
        ref = _scipy_times(g, cm.delays, s)
        np.testing.assert_array_equal(x.first_spike, np.where(ref <= x.steps, ref, -1))  # all by the goal step
        with pytest.raises(ValueError):
            auto.query(s, t, times=np.empty(3, np.int64))  # a times array of the wrong size is refused
        if readout == "causal":
            assert m.plan(s, t).nodes == x.nodes  # the public call, on the grid engine
            assert x.delay_cost == int(dijkstra(g.to_csr_matrix(cm.delays), indices=s)[t])


def test_queries_see_delays_changed_in_place_between_waves():
    # incremental replanning changes the layout's delays in place (cells removed, returned, re-costed) and
    # the same query object then plans afresh: every answer is that of a query built on the new delays
    from spikenav.swp.grid import GridLayout

    rng = np.random.default_rng(11)
    cost = rng.integers(1, 11, (23, 31))
    gq = GridQuery(GridLayout.from_cell_costs(cost, 1.0))
    rp = Replanner(gq, 0)
    n = cost.size
    for step in range(12):
        nodes = rng.choice(np.arange(1, n), 25, replace=False)
        new = rng.integers(0, 11, 25)  # 0 removes the cell
        rp.replan(nodes, new)
        cost.reshape(-1)[nodes] = new
        s, t = (int(v) for v in rng.choice(np.flatnonzero(cost.reshape(-1) > 0), 2, replace=False))
        g = WaypointGraph.grid(*cost.shape, 1.0, removed=[tuple(rc) for rc in np.argwhere(cost == 0)])
        keep = np.flatnonzero(cost.reshape(-1) > 0)  # node ids of the graph with the removed cells left out
        d = cost.reshape(-1)[keep][g.indices]
        pq = engine.PathQuery(g.indptr, g.indices, d, g.edge_length_m)
        si, ti = int(np.searchsorted(keep, s)), int(np.searchsorted(keep, t))
        gt, spikes = pq.wave(si, ti)
        ref = pq.workspace.t_first.copy()
        times = np.full(n, -7, np.int64)
        try:
            path = gq(s, t, times=times)
        except Exception as exc:
            assert gt < 0, exc
            continue
        assert gt >= 0 and (gq.last[1], gq.last[2]) == (gt, spikes)
        np.testing.assert_array_equal(keep[pq(si, ti)], path)
        np.testing.assert_array_equal(times[keep], ref)
        assert np.all(times[cost.reshape(-1) == 0] == -1)
        assert gq.events == wavefront_counts(g.edge_src, d, ref, gt)[1]
        assert gq.times(s) == int((_scipy_times(g, d, si) >= 0).sum())


def test_grid_with_one_way_steps_keeps_per_direction_delays():
    # the cost of entering a cell, but some steps exist one way only: one delay per cell cannot say
    # which, so the layout keeps 8 per cell; the answers stay the CSR engine's and scipy's
    rng = np.random.default_rng(5)
    full = WaypointGraph.grid(9, 13, 5.0, removed=[(4, c) for c in range(2, 11)])
    keep = rng.random(full.n_edges) > 0.2
    src, dst = full.edge_src[keep], full.indices[keep]
    g = WaypointGraph.from_edges(full.rowcol, full.xy, src, dst, shape=full.shape)
    d = rng.integers(1, 11, g.n_nodes)[g.indices]
    gq = GridQuery.from_graph(g, d, g.edge_length_m)
    assert gq is not None and len(gq.layout.dcell) == 0 and len(gq.layout.ddir) > 0
    pq = engine.PathQuery(g.indptr, g.indices, d, g.edge_length_m)
    for s in (0, 50, g.n_nodes - 1):
        gq.times(s)
        np.testing.assert_array_equal(gq.first_spike(), _scipy_times(g, d, s))
        for t in (3, 77, g.n_nodes - 2):
            if t != s and pq.wave(s, t)[0] >= 0:
                np.testing.assert_array_equal(gq(s, t), pq(s, t))
