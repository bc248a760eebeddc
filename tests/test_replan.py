"""Incremental replanning: the repaired first-spike times and paths equal a fresh wave's, and
D* Lite's replanned path costs the same, for rises, falls, removals and returns."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from spikenav.core.errors import NoPathError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners.dstar_lite import DStarLitePlanner
from spikenav.swp.grid import GridQuery
from spikenav.swp.replan import ReplanError, Replanner


def _fresh(rows, cols, cost, source, lengths):
    """A fresh wave on the current costs (cost 0: no cell), built from scratch."""
    full = WaypointGraph.grid(rows, cols, 5.0)
    present = cost > 0
    keep = np.nonzero(present)[0]
    g = WaypointGraph.grid(rows, cols, 5.0, removed=[tuple(full.rowcol[i]) for i in np.nonzero(~present)[0]])
    d = cost[keep][g.indices]
    gq = GridQuery.from_graph(g, d, g.edge_length_m if lengths else None)
    s = int(np.searchsorted(keep, source))
    gq.times(s)
    times = np.full(len(cost), -1, np.int64)
    times[keep] = gq.first_spike()
    return g, d, gq, keep, s, times


@settings(max_examples=40, deadline=None)
@given(
    rows=st.integers(2, 9),
    cols=st.integers(2, 9),
    seed=st.integers(0, 2**31),
    lengths=st.booleans(),
    kind=st.sampled_from(["rise", "fall", "mixed", "remove", "return"]),
)
def test_repair_equals_fresh_wave_and_dstar(rows, cols, seed, lengths, kind):
    rng = np.random.default_rng(seed)
    full = WaypointGraph.grid(rows, cols, 5.0)
    n = full.n_nodes
    cost = rng.integers(1, 11, n)
    source = int(rng.integers(n))
    gq = GridQuery.from_graph(full, cost[full.indices], full.edge_length_m if lengths else None)
    rp = Replanner(gq, source)
    for _ in range(3):
        k = int(rng.integers(1, min(6, n) + 1))
        nodes = rng.choice(n, k, replace=False)
        old = cost[nodes]
        if kind == "rise":
            new = np.minimum(old + rng.integers(1, 9, k), 10)
        elif kind == "fall":
            new = np.maximum(old - rng.integers(1, 9, k), 1)
        elif kind == "remove":
            new = np.zeros(k, np.int64)
        elif kind == "return":
            new = np.where(old == 0, rng.integers(1, 11, k), 0)
        else:
            new = rng.integers(0, 11, k)
        new = np.where(nodes == source, np.maximum(new, 1), new)
        rp.replan(nodes, new)
        cost[nodes] = new
        g, d, fresh_q, keep, s, times = _fresh(rows, cols, cost, source, lengths)
        np.testing.assert_array_equal(rp.first_spike(), times)
        ref = dijkstra(g.to_csr_matrix(d), indices=s)
        np.testing.assert_array_equal(times[keep], np.where(np.isfinite(ref), ref, -1))
        goals = [int(x) for x in rng.choice(keep, min(3, len(keep)), replace=False) if x != source and times[x] >= 0]
        for goal in goals:
            path = rp.path(goal)
            np.testing.assert_array_equal(path, keep[fresh_q(s, int(np.searchsorted(keep, goal)))])
            # D* Lite on the same map (a dear edge for a removed cell) finds a path of the same cost
            cm = CostMap(
                cost[full.indices].astype(np.float64) + np.where(cost[full.indices] == 0, 1e6, 0),
                np.maximum(cost[full.indices], 1),
                ("x",),
            )
            ds = DStarLitePlanner(full, cm).plan(source, goal)
            assert ds.normalized_cost == pytest.approx(float(times[goal]))


def test_dstar_lite_replan_agrees_after_a_patch():
    rng = np.random.default_rng(3)
    rows, cols = 24, 30
    full = WaypointGraph.grid(rows, cols, 1.0)
    cost = rng.integers(1, 11, full.n_nodes)
    gq = GridQuery.from_graph(full, cost[full.indices], full.edge_length_m)
    s, goal = 0, full.n_nodes - 1
    rp = Replanner(gq, s)
    cm = CostMap(cost[full.indices].astype(np.float64), cost[full.indices], ("x",))
    ds = DStarLitePlanner(full, cm)
    ds.plan(s, goal)
    path = rp.path(goal)
    mid = full.rowcol[path[len(path) // 2]]
    patch = np.array(
        [
            full.node((r, c))
            for r in range(max(mid[0] - 2, 0), min(mid[0] + 3, rows))
            for c in range(max(mid[1] - 2, 0), min(mid[1] + 3, cols))
            if (r, c) not in ((0, 0),)
        ]
    )
    refired = rp.replan(patch, 0)
    assert 0 < refired < full.n_nodes
    into = np.isin(full.indices, patch)
    ds.update_costs(np.nonzero(into)[0], 1e6)
    new_path = rp.path(goal)
    assert not np.isin(new_path, patch).any()
    assert ds.replan().normalized_cost == pytest.approx(float(rp.first_spike()[goal]))
    # and back: the patch is lifted, the old path returns
    rp.replan(patch, cost[patch])
    np.testing.assert_array_equal(rp.path(goal), path)


def test_replan_refuses_bad_changes():
    g = WaypointGraph.grid(4, 4, 1.0)
    gq = GridQuery.from_graph(g, np.arange(1, g.n_nodes + 1)[g.indices])
    rp = Replanner(gq, 0)
    with pytest.raises(ReplanError):
        rp.replan([0], 0)  # the source
    with pytest.raises(ReplanError):
        rp.replan([99], 3)
    with pytest.raises(ReplanError):
        rp.replan([3], 100000)
    per_edge = GridQuery.from_graph(g, np.random.default_rng(0).integers(1, 9, g.n_edges))
    with pytest.raises(ReplanError):
        Replanner(per_edge, 0)


@settings(max_examples=30, deadline=None)
@given(rows=st.integers(2, 10), cols=st.integers(2, 10), seed=st.integers(0, 2**31), lengths=st.booleans())
def test_repair_on_a_map_with_holes_keeps_the_query_exact(rows, cols, seed, lengths):
    # a graph with missing cells (node <-> cell tables), mixed changes; scipy on the changed graph is the
    # reference, and the shared GridQuery (whose neighbour counts the repair keeps) counts the same events
    from spikenav.swp.neurocost import wavefront_counts

    rng = np.random.default_rng(seed)
    holes = [(r, c) for r in range(rows) for c in range(cols) if rng.random() < 0.2]
    g = WaypointGraph.grid(rows, cols, 5.0, removed=holes[: rows * cols - 2])
    n = g.n_nodes
    cost = rng.integers(1, 11, n)
    source = int(rng.integers(n))
    gq = GridQuery.from_graph(g, cost[g.indices], g.edge_length_m if lengths else None)
    assert gq.layout.full == (n == rows * cols)
    rp = Replanner(gq, source)
    for _ in range(3):
        k = int(rng.integers(1, min(5, n) + 1))
        nodes = rng.choice(n, k, replace=False)
        new = rng.integers(0, 11, k)
        new = np.where(nodes == source, np.maximum(new, 1), new)
        rp.replan(nodes, new)
        cost[nodes] = new
        d = cost[g.indices]
        alive = (d > 0) & (cost[g.edge_src] > 0)
        from scipy.sparse import csr_matrix

        M = csr_matrix((d[alive].astype(float), (g.edge_src[alive], g.indices[alive])), shape=(n, n))
        ref = dijkstra(M, indices=source)
        ref = np.where(np.isfinite(ref), ref, -1).astype(np.int64)
        np.testing.assert_array_equal(rp.first_spike(), ref)
        gq.times(source)  # a fresh wave on the shared, changed delays
        np.testing.assert_array_equal(gq.first_spike(), ref)
        src, dd = g.edge_src[alive], d[alive]
        assert gq.events == wavefront_counts(src, dd, ref, int(ref.max()))[1]
        for goal in rng.choice(n, min(3, n), replace=False):
            goal = int(goal)
            if goal != source and ref[goal] >= 0:
                path = rp.path(goal)
                np.testing.assert_array_equal(path, gq(source, goal))
                assert int(cost[path[1:]].sum()) == ref[goal]


def test_repair_when_a_new_delay_needs_wider_times():
    # per-cell delays stored as uint16: a change to a large delay moves the times to int64, exactly
    g = WaypointGraph.grid(3, 4, 1.0)
    cost = np.arange(1, g.n_nodes + 1) * 300
    gq = GridQuery.from_graph(g, cost[g.indices])
    assert gq.t_first.dtype == np.int32 and gq.layout.dcell.dtype == np.uint16
    rp = Replanner(gq, 0)
    gq.n = 2**20  # as if the map were large: (n + 1) * max_delay no longer fits int32
    rp.replan([5, 6], [60000, 2])
    gq.n = g.n_nodes
    assert rp.t.dtype == np.int64
    cost[[5, 6]] = [60000, 2]
    ref = dijkstra(g.to_csr_matrix(cost[g.indices]), indices=0)
    np.testing.assert_array_equal(rp.first_spike(), ref.astype(np.int64))
    np.testing.assert_array_equal(rp.path(g.n_nodes - 1), gq(0, g.n_nodes - 1))


# ---------------------------------------------------------------- targeted cases of the repair's code paths
def _check_against_fresh(rp, cost, rows, cols, source, goals, lengths=True):
    """The replanner's times equal scipy's Dijkstra on the current costs (0: no cell), and its
    paths equal a fresh wave's on a graph built from scratch."""
    g, d, fresh_q, keep, s, times = _fresh(rows, cols, cost, source, lengths)
    np.testing.assert_array_equal(rp.first_spike(), times)
    ref = dijkstra(g.to_csr_matrix(d), indices=s)
    np.testing.assert_array_equal(times[keep], np.where(np.isfinite(ref), ref, -1))
    for goal in goals:
        if times[goal] < 0 or goal == source:
            continue
        np.testing.assert_array_equal(rp.path(goal), keep[fresh_q(s, int(np.searchsorted(keep, goal)))])
    return times


@settings(max_examples=25, deadline=None)
@given(rows=st.integers(3, 12), cols=st.integers(3, 12), seed=st.integers(0, 2**31), top=st.sampled_from([1, 2, 3]))
def test_repair_with_many_ties(rows, cols, seed, top):
    # costs 1..top: most neurons have several tight inputs, so a lost input rarely changes a time
    rng = np.random.default_rng(seed)
    full = WaypointGraph.grid(rows, cols, 1.0)
    n = full.n_nodes
    cost = rng.integers(1, top + 1, n)
    source = int(rng.integers(n))
    rp = Replanner(GridQuery.from_graph(full, cost[full.indices], full.edge_length_m), source)
    for _ in range(4):
        nodes = rng.choice(n, int(rng.integers(1, min(8, n) + 1)), replace=False)
        new = rng.integers(0, top + 2, len(nodes))
        new = np.where(nodes == source, np.maximum(new, 1), new)
        rp.replan(nodes, new)
        cost[nodes] = new
        _check_against_fresh(rp, cost, rows, cols, source, rng.choice(n, 4))


def _random_replanner(seed, rows, cols, source=0):
    """A replanner on a rows x cols grid of random cell costs 1..10; also the graph and the costs."""
    rng = np.random.default_rng(seed)
    full = WaypointGraph.grid(rows, cols, 1.0)
    cost = rng.integers(1, 11, full.n_nodes)
    source = int(rng.integers(full.n_nodes)) if source is None else source
    return (
        rng,
        full,
        cost,
        source,
        Replanner(GridQuery.from_graph(full, cost[full.indices], full.edge_length_m), source),
    )


def _square(rows, cols, r0, c0, h):
    return np.array(
        [
            r * cols + c
            for r in range(r0 - h, r0 + h + 1)
            for c in range(c0 - h, c0 + h + 1)
            if 0 <= r < rows and 0 <= c < cols
        ],
        np.int64,
    )


def test_patch_at_the_goal_then_lifted():
    rows, cols = 20, 25
    rng, full, cost, source, rp = _random_replanner(7, rows, cols)
    base = cost.copy()
    goal = full.n_nodes - 1
    first = rp.path(goal)
    ring = _square(rows, cols, rows - 1, cols - 1, 2)
    ring = ring[ring != goal]
    rp.replan([goal], 40)  # the goal itself dearer: its time rises, the path may not change
    cost[goal] = 40
    times = _check_against_fresh(rp, cost, rows, cols, source, [goal])
    assert times[goal] > rp.gq.layout.max_delay
    rp.replan(ring, 0)  # walled in: the goal never fires, as on a fresh wave
    cost[ring] = 0
    times = _check_against_fresh(rp, cost, rows, cols, source, [])
    assert times[goal] == -1 and rp.last_refired >= 1
    with pytest.raises(NoPathError):
        rp.path(goal)
    rp.replan(np.append(ring, goal), base[np.append(ring, goal)])  # lifted: the first wave's times and path
    cost[:] = base
    _check_against_fresh(rp, cost, rows, cols, source, [goal])
    np.testing.assert_array_equal(rp.path(goal), first)


def test_patch_off_the_path_refires_only_what_changes():
    rows, cols = 30, 30
    rng, full, cost, source, rp = _random_replanner(11, rows, cols)
    goal = full.n_nodes - 1
    before = rp.first_spike()
    path = rp.path(goal)
    far = _square(rows, cols, rows - 3, 2, 1)  # a corner far from the diagonal path
    assert not np.isin(far, path).any()
    rp.replan(far, 0)
    cost[far] = 0
    after = _check_against_fresh(rp, cost, rows, cols, source, [goal])
    np.testing.assert_array_equal(rp.path(goal), path)
    changed = int(np.count_nonzero(after != before))
    assert 0 < changed and rp.last_refired == changed  # exactly the neurons whose time changed fired again


def test_many_repairs_in_a_row_stay_exact_and_return_to_the_first_wave():
    rows, cols = 24, 28
    rng, full, cost, source, rp = _random_replanner(5, rows, cols, source=None)
    base = cost.copy()
    first = rp.first_spike()
    for k in range(25):
        r, c = int(rng.integers(rows)), int(rng.integers(cols))
        cells = _square(rows, cols, r, c, int(rng.integers(0, 3)))
        cells = cells[cells != source]
        if not len(cells):
            continue
        new = rng.integers(0, 14, len(cells)) if k % 3 else base[cells]  # rises, falls, removals, returns
        rp.replan(cells, new)
        cost[cells] = new
        if k % 5 == 4:
            _check_against_fresh(rp, cost, rows, cols, source, rng.choice(full.n_nodes, 3))
    rp.replan(np.arange(full.n_nodes)[np.arange(full.n_nodes) != source], base[np.arange(full.n_nodes) != source])
    np.testing.assert_array_equal(rp.first_spike(), first)


def test_a_wall_cuts_a_region_off_and_back():
    # the lost neurons behind a full wall never fire again (-1), as on a fresh wave; lifting it restores them
    rows, cols = 12, 16
    full = WaypointGraph.grid(rows, cols, 1.0)
    cost = np.random.default_rng(2).integers(1, 6, full.n_nodes)
    base = cost.copy()
    rp = Replanner(GridQuery.from_graph(full, cost[full.indices]), 0)
    first = rp.first_spike()
    wall = np.array([r * cols + 8 for r in range(rows)])
    rp.replan(wall, 0)
    cost[wall] = 0
    times = _check_against_fresh(rp, cost, rows, cols, 0, [5, full.n_nodes - 1], lengths=False)
    behind = np.arange(full.n_nodes) % cols > 8
    assert np.all(times[behind] == -1) and rp.last_refired == int(np.count_nonzero(first != times))
    rp.replan(wall[::2], base[wall[::2]])  # every other cell back: the region fires again, later than at first
    cost[wall[::2]] = base[wall[::2]]
    times = _check_against_fresh(rp, cost, rows, cols, 0, [full.n_nodes - 1], lengths=False)
    assert np.all(times[behind] >= first[behind])
    rp.replan(wall, base[wall])
    np.testing.assert_array_equal(rp.first_spike(), first)
