"""Goal-directed replanning (``Replanner(query, start, goal=...)``, LPA*): after every repair the goal's
time and path equal a fresh wave's, and every other public answer (``first_spike``, ``path`` to
another goal) too, whatever the work the repairs left queued; checked against scipy's Dijkstra on
the same integer delays, a fresh ``GridQuery`` wave built from scratch and D* Lite."""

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
from spikenav.swp.grid import GridLayout, GridQuery
from spikenav.swp.replan import ReplanError, Replanner


def _reference(rows, cols, cost, source):
    """scipy's times on the current cell costs (0: no cell) and a fresh wave's query on a graph built
    from scratch; returns (times per node of the full grid, fresh query, kept node ids, source id)."""
    full = WaypointGraph.grid(rows, cols, 1.0)
    present = cost > 0
    keep = np.nonzero(present)[0]
    g = WaypointGraph.grid(rows, cols, 1.0, removed=[tuple(full.rowcol[i]) for i in np.nonzero(~present)[0]])
    d = cost[keep][g.indices]
    s = int(np.searchsorted(keep, source))
    ref = dijkstra(g.to_csr_matrix(d), indices=s)
    times = np.full(len(cost), -1, np.int64)
    times[keep] = np.where(np.isfinite(ref), ref, -1)
    return times, GridQuery.from_graph(g, d, g.edge_length_m), keep, s


def _check_path(rp, goal, times, fresh, keep, s):
    if times[goal] < 0:
        with pytest.raises(NoPathError):
            rp.path(goal)
        return None
    path = rp.path(goal)
    np.testing.assert_array_equal(path, keep[fresh(s, int(np.searchsorted(keep, goal)))])
    return path


def _dstar_cost(rows, cols, cost, source, goal):
    full = WaypointGraph.grid(rows, cols, 1.0)
    into = cost[full.indices]
    cm = CostMap(into.astype(np.float64) + np.where(into == 0, 1e6, 0), np.maximum(into, 1), ("x",))
    return DStarLitePlanner(full, cm).plan(source, goal).normalized_cost


@settings(max_examples=150, deadline=None)
@given(rows=st.integers(2, 11), cols=st.integers(2, 11), seed=st.integers(0, 2**31), top=st.sampled_from([2, 3, 10]))
def test_goal_directed_repairs_equal_a_fresh_wave(rows, cols, seed, top):
    # random sequences of rises, drops (below the heuristic's delays too), removals and returns; the
    # goal's path after each, and at random points first_spike() and the path to another goal
    rng = np.random.default_rng(seed)
    n = rows * cols
    cost = rng.integers(1, top + 1, n)
    source, goal = (int(x) for x in rng.integers(n, size=2))
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), source, goal=goal)
    dstar_checked = False
    for step in range(8):
        k = int(rng.integers(1, min(8, n) + 1))
        nodes = rng.choice(n, k, replace=False)
        kind = rng.integers(4)
        if kind == 0:  # rises
            new = cost[nodes] + rng.integers(1, 5, k)
        elif kind == 1:  # drops (a removed cell stays removed)
            new = np.where(cost[nodes] > 0, np.maximum(cost[nodes] - rng.integers(1, 4, k), 1), 0)
        elif kind == 2:  # removals and returns
            new = np.where(cost[nodes] == 0, rng.integers(1, top + 1, k), 0)
        else:
            new = rng.integers(0, top + 2, k)
        new = np.where(nodes == source, np.maximum(new, 1), new)
        rp.replan(nodes, new)
        cost[nodes] = new
        times, fresh, keep, s = _reference(rows, cols, cost, source)
        _check_path(rp, goal, times, fresh, keep, s)
        if not dstar_checked and times[goal] > 0 and rng.random() < 0.3:
            assert _dstar_cost(rows, cols, cost, source, goal) == pytest.approx(float(times[goal]))
            dstar_checked = True
        if rng.random() < 0.3:
            _check_path(rp, int(rng.integers(n)), times, fresh, keep, s)
        if rng.random() < 0.3:
            np.testing.assert_array_equal(rp.first_spike(), times)
    np.testing.assert_array_equal(rp.first_spike(), _reference(rows, cols, cost, source)[0])


def _map(seed, rows, cols, top=10):
    rng = np.random.default_rng(seed)
    return rng, rng.integers(1, top + 1, rows * cols)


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


def test_a_patch_on_the_path_and_back_with_the_queue_kept():
    rows, cols = 40, 50
    rng, cost = _map(4, rows, cols)
    base = cost.copy()
    goal = rows * cols - 1
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), 0, goal=goal)
    exact = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), 0)
    first = rp.path(goal)
    mid = int(first[len(first) // 2])
    patch = _square(rows, cols, mid // cols, mid % cols, 2)
    for _ in range(3):  # patch on, patch off: the goal's answers stay exact, the rest is left queued
        rp.replan(patch, 0)
        changed = exact.replan(patch, 0)
        cost[patch] = 0
        times, fresh, keep, s = _reference(rows, cols, cost, 0)
        path = _check_path(rp, goal, times, fresh, keep, s)
        assert not np.isin(path, patch).any()
        assert 0 < rp.last_refired < changed  # fewer neurons fire again than the times that changed
        rp.replan(patch, base[patch])
        exact.replan(patch, base[patch])
        cost[:] = base
        np.testing.assert_array_equal(rp.path(goal), first)
    rp.replan(patch, 0)
    cost[patch] = 0
    times = _reference(rows, cols, cost, 0)[0]
    np.testing.assert_array_equal(rp.first_spike(), times)  # completes the queued work
    assert rp.last_popped > 0
    np.testing.assert_array_equal(rp.first_spike(), times)
    assert rp.last_popped == 0  # nothing left to do


def test_patch_at_the_goal_cut_off_and_reconnected():
    rows, cols = 20, 25
    rng, cost = _map(7, rows, cols)
    base = cost.copy()
    goal = rows * cols - 1
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), 0, goal=goal)
    first = rp.path(goal)
    rp.replan([goal], 40)  # the goal dearer: its time rises
    cost[goal] = 40
    times, fresh, keep, s = _reference(rows, cols, cost, 0)
    _check_path(rp, goal, times, fresh, keep, s)
    rp.replan([goal], 1)  # cheaper than the heuristic assumed
    cost[goal] = 1
    times, fresh, keep, s = _reference(rows, cols, cost, 0)
    _check_path(rp, goal, times, fresh, keep, s)
    ring = _square(rows, cols, rows - 1, cols - 1, 2)
    ring = ring[ring != goal]
    rp.replan(ring, 0)  # walled in: no spike reaches it
    cost[ring] = 0
    with pytest.raises(NoPathError):
        rp.path(goal)
    np.testing.assert_array_equal(rp.first_spike(), _reference(rows, cols, cost, 0)[0])
    rp.replan([goal], 0)  # the goal removed, then back
    cost[goal] = 0
    with pytest.raises(NoPathError):
        rp.path(goal)
    gap = ring[ring % cols == cols - 1]  # a gap in the wall (the column above the goal) while it is away
    rp.replan(gap, base[gap])
    cost[gap] = base[gap]
    rp.replan([goal], 3)
    cost[goal] = 3
    times, fresh, keep, s = _reference(rows, cols, cost, 0)
    assert times[goal] > 0
    _check_path(rp, goal, times, fresh, keep, s)
    rp.replan(np.append(ring, goal), base[np.append(ring, goal)])
    cost[:] = base
    np.testing.assert_array_equal(rp.path(goal), first)
    np.testing.assert_array_equal(rp.first_spike(), _reference(rows, cols, cost, 0)[0])


@settings(max_examples=25, deadline=None)
@given(rows=st.integers(3, 12), cols=st.integers(3, 12), seed=st.integers(0, 2**31))
def test_ties_keep_the_causal_tie_break(rows, cols, seed):
    # costs 1..2: many equal-delay inputs, so the readout's tie-breaks (shortest route, lowest id) decide
    rng, cost = _map(seed, rows, cols, top=2)
    n = rows * cols
    source, goal = 0, n - 1
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), source, goal=goal)
    for _ in range(5):
        nodes = rng.choice(n, int(rng.integers(1, min(6, n) + 1)), replace=False)
        new = rng.integers(0, 4, len(nodes))
        new = np.where(nodes == source, np.maximum(new, 1), new)
        rp.replan(nodes, new)
        cost[nodes] = new
        times, fresh, keep, s = _reference(rows, cols, cost, source)
        _check_path(rp, goal, times, fresh, keep, s)


def test_the_buckets_grow_when_times_outgrow_them():
    # a cheap map whose every cell becomes dear: keys pass the buckets sized for the first waves
    rows, cols = 30, 30
    cost = np.ones(rows * cols, np.int64)
    goal = rows * cols - 1
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), 0, goal=goal)
    buckets = len(rp._Q)
    rng = np.random.default_rng(0)
    cost[1:] = rng.integers(150, 250, rows * cols - 1)
    rp.replan(np.arange(1, rows * cols), cost[1:])
    assert len(rp._Q) > buckets
    times, fresh, keep, s = _reference(rows, cols, cost, 0)
    _check_path(rp, goal, times, fresh, keep, s)
    np.testing.assert_array_equal(rp.first_spike(), times)


def test_goal_directed_on_a_map_with_holes():
    rng = np.random.default_rng(9)
    rows, cols = 15, 18
    holes = [(r, c) for r in range(rows) for c in range(cols) if rng.random() < 0.15 and (r, c) != (0, 0)]
    g = WaypointGraph.grid(rows, cols, 1.0, removed=holes)
    n = g.n_nodes
    cost = rng.integers(1, 11, n)
    goal = n - 1
    rp = Replanner(GridQuery.from_graph(g, cost[g.indices], g.edge_length_m), 0, goal=goal)
    for _ in range(6):
        nodes = rng.choice(n, 6, replace=False)
        new = np.where(nodes == 0, 1, rng.integers(0, 12, 6))
        rp.replan(nodes, new)
        cost[nodes] = new
        d = cost[g.indices]
        alive = (d > 0) & (cost[g.edge_src] > 0)
        from scipy.sparse import csr_matrix

        M = csr_matrix((d[alive].astype(float), (g.edge_src[alive], g.indices[alive])), shape=(n, n))
        ref = dijkstra(M, indices=0)
        ref = np.where(np.isfinite(ref), ref, -1).astype(np.int64)
        if ref[goal] >= 0:
            path = rp.path(goal)
            assert int(cost[path[1:]].sum()) == ref[goal]
            rp.gq.times(0)  # a fresh wave on the shared, changed delays
            np.testing.assert_array_equal(path, rp.gq(0, goal))
        else:
            with pytest.raises(NoPathError):
                rp.path(goal)
    np.testing.assert_array_equal(rp.first_spike(), ref)


def test_goal_out_of_range_is_refused():
    gq = GridQuery(GridLayout.from_cell_costs(np.ones((4, 4), np.int64), 1.0))
    for bad in (-1, 16, 99):
        with pytest.raises(ReplanError):
            Replanner(gq, 0, goal=bad)
    rp = Replanner(gq, 0, goal=15)
    with pytest.raises(ReplanError):
        rp.replan([0], 0)  # the source
    with pytest.raises(ReplanError):
        rp.path(16)


def test_goal_beside_the_source_dearer_than_its_old_time():
    # the goal's stale time minus its new delay is below 0 (its key is clipped): still exact
    rows, cols = 4, 5
    cost = np.ones(rows * cols, np.int64)
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(cost.reshape(rows, cols), 1.0)), 0, goal=1)
    for new in (9, 2, 30, 1, 0, 4):
        rp.replan([1], new)
        cost[1] = new
        times, fresh, keep, s = _reference(rows, cols, cost, 0)
        _check_path(rp, 1, times, fresh, keep, s)
        rp.replan([5, 6], [new + 1, 0])
        cost[[5, 6]] = [new + 1, 0]
        times, fresh, keep, s = _reference(rows, cols, cost, 0)
        _check_path(rp, 1, times, fresh, keep, s)
    np.testing.assert_array_equal(rp.first_spike(), times)


def test_the_replan_benchmark_checks_its_results():
    # the bench case (quick: a 60x60 map) times every repair and verifies outside the timed region:
    # paths = a fresh wave's, costs = D* Lite's, first_spike() = a fresh full wave's
    from spikenav.bench.cases import Context
    from spikenav.bench.cases_replan import case_replan

    out = case_replan(Context(quick=True))
    assert out["verified"] is True
    assert out["times_changed"] > out["refired"] > 0  # fewer fire again than the times that changed
    assert len(out["first_spike_complete_s"]) == len(out["full_wave_s"]) >= 1
