"""Planners: optimality against scipy, validity, reproducibility, incremental D* Lite, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra as sp_dijkstra

from spikenav.core.errors import NoPathError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap, to_delays
from spikenav.planners import available, make_planner
from spikenav.planners._swp_batch import swp_plan_many

OPTIMAL = ("astar_admissible", "dijkstra", "dstar_lite")
ALL = ("astar", "astar_admissible", "astar_legacy", "dijkstra", "dstar_lite", "naive", "rrtstar", "swp")


def costmap_for(graph, rng, lo=1.0, hi=10.0):
    v = rng.uniform(lo, hi, graph.n_edges)
    return CostMap(v, to_delays(v), ("test",), 1)


def random_grid(rng, rows, cols, p_remove=0.15):
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [c for c in cells if rng.random() < p_remove][: len(cells) - 2]
    return WaypointGraph.grid(rows, cols, 5.0, removed=removed)


def random_sparse(rng, n, p):
    """Random directed graph on random cells (edges may span several cells)."""
    rc = np.column_stack([rng.integers(0, 8, n), rng.integers(0, 8, n)])
    _, idx = np.unique(rc, axis=0, return_index=True)
    rc = rc[np.sort(idx)]
    n = len(rc)
    src, dst = np.nonzero(rng.random((n, n)) < p)
    keep = src != dst
    xy = rc[:, ::-1] * np.array([5.0, -5.0])
    return WaypointGraph.from_edges(rc, xy, src[keep], dst[keep])


def valid_path(graph, path, s, g):
    assert path[0] == s and path[-1] == g
    graph.path_edges(list(path))  # raises on a missing edge


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(2, 7), cols=st.integers(2, 7), sparse=st.booleans())
def test_optimal_planners_equal_scipy(seed, rows, cols, sparse):
    rng = np.random.default_rng(seed)
    graph = random_sparse(rng, rows * cols, 0.25) if sparse else random_grid(rng, rows, cols)
    if graph.n_nodes < 2 or graph.n_edges == 0:
        return
    cm = costmap_for(graph, rng)
    D = sp_dijkstra(graph.to_csr_matrix(cm.values))
    Dd = sp_dijkstra(graph.to_csr_matrix(cm.delays.astype(float)))
    S, G = np.meshgrid(np.arange(graph.n_nodes), np.arange(graph.n_nodes), indexing="ij")
    S, G = S.ravel(), G.ravel()
    reach = np.isfinite(D[S, G])
    for name in OPTIMAL + ("astar", "astar_legacy"):
        b = make_planner(name, graph, cm).plan_many(S, G)
        assert np.array_equal(b.found, reach), name
        sc = b.score(graph, cm)
        c = sc["normalized_cost"][reach]
        if name in OPTIMAL:
            np.testing.assert_allclose(c, D[S, G][reach], rtol=1e-9, atol=1e-9, err_msg=name)
        else:
            assert np.all(c >= D[S, G][reach] - 1e-9), name  # never better than the optimum
    # SWP (causal readout) is optimal on the integer delays
    b = swp_plan_many(graph, cm, S, G, readout="causal")
    assert np.array_equal(b.found, reach)
    np.testing.assert_array_equal(b.score(graph, cm)["delay_cost"][reach], Dd[S, G][reach].astype(np.int64))


def test_single_queries_match_batches():
    rng = np.random.default_rng(1)
    graph = random_grid(rng, 6, 6)
    cm = costmap_for(graph, rng)
    S, G = np.nonzero(np.isfinite(sp_dijkstra(graph.to_csr_matrix(cm.values))))
    for name in ALL:
        p = make_planner(name, graph, cm)
        if not hasattr(p, "plan_many"):
            continue
        b = p.plan_many(S, G)
        q = make_planner(name, graph, cm)
        for k in range(0, len(S), 7):
            r = q.plan(int(S[k]), int(G[k]))
            assert list(r.nodes) == list(b[k]), (name, S[k], G[k])
            assert r.planner == name


def test_astar_heuristics():
    graph = WaypointGraph.grid(5, 5)
    v = np.ones(graph.n_edges)
    cm = CostMap(v, to_delays(v), ("t",), 1)
    a = make_planner("astar", graph, cm)
    assert a.heuristic(0, 24) == pytest.approx(np.hypot(4, 4))
    b = make_planner("astar_admissible", graph, cm)
    assert b.heuristic(0, 24) == pytest.approx(4.0)
    # the Euclidean heuristic overestimates a unit-cost diagonal route: inadmissible
    assert a.heuristic(0, 24) > sp_dijkstra(graph.to_csr_matrix(v))[0, 24]


def test_astar_legacy_accumulates_parent_priority():
    # 1 x 4 corridor, unit delays: g(child) = f(parent) + 1 still finds the only path
    graph = WaypointGraph.grid(1, 4)
    v = np.ones(graph.n_edges)
    cm = CostMap(v, to_delays(v), ("t",), 1)
    r = make_planner("astar_legacy", graph, cm).plan(0, 3)
    assert r.nodes == [0, 1, 2, 3]
    # on a 3x3 grid with a cheap detour the legacy search is pulled towards the goal line
    rng = np.random.default_rng(3)
    graph = random_grid(rng, 8, 8, 0.0)
    cm = costmap_for(graph, rng)
    legacy = make_planner("astar_legacy", graph, cm)
    uniform = make_planner("astar_legacy", graph, cm, uniform=True)
    assert legacy.plan(0, 63).normalized_cost >= make_planner("dijkstra", graph, cm).plan(0, 63).normalized_cost - 1e-9
    assert len(uniform.plan(0, 63).nodes) == 8  # unit delays: the straight diagonal


def test_rrtstar_reproducible_and_valid():
    rng = np.random.default_rng(5)
    graph = random_grid(rng, 7, 7, 0.1)
    cm = costmap_for(graph, rng)
    S, G = np.nonzero(np.isfinite(sp_dijkstra(graph.to_csr_matrix(cm.values))))
    a = make_planner("rrtstar", graph, cm, seed=11).plan_many(S, G)
    b = make_planner("rrtstar", graph, cm, seed=11).plan_many(S, G)
    c = make_planner("rrtstar", graph, cm, seed=12).plan_many(S, G)
    assert np.array_equal(a.flat, b.flat) and np.array_equal(a.offsets, b.offsets)
    assert not (np.array_equal(a.flat, c.flat) and np.array_equal(a.offsets, c.offsets))
    assert a.found.all()
    for k in range(len(S)):
        valid_path(graph, a[k], S[k], G[k])
    D = sp_dijkstra(graph.to_csr_matrix(cm.values))
    assert np.all(a.score(graph, cm)["normalized_cost"] >= D[S, G] - 1e-9)


def test_dstar_lite_incremental_matches_dijkstra():
    rng = np.random.default_rng(7)
    graph = random_grid(rng, 9, 9, 0.1)
    cm = costmap_for(graph, rng)
    p = make_planner("dstar_lite", graph, cm)
    goal = graph.n_nodes - 1
    start = 0
    for it in range(40):
        try:
            r = p.plan(start, goal)
        except NoPathError:
            assert not np.isfinite(sp_dijkstra(graph.to_csr_matrix(p.costs), indices=[start])[0, goal])
        else:
            want = sp_dijkstra(graph.to_csr_matrix(p.costs), indices=[start])[0, goal]
            assert r.normalized_cost == pytest.approx(want, rel=1e-9, abs=1e-9)
            valid_path(graph, r.nodes, start, goal)
            if it % 4 == 3 and len(r.nodes) > 2:
                start = r.nodes[1]  # the robot moves along its path
        k = int(rng.integers(1, 25))
        e = rng.choice(graph.n_edges, k, replace=False)
        new = rng.uniform(0.5, 12.0, k) if it % 10 == 9 else rng.uniform(1.0, 10.0, k)
        p.update_costs(e, new)
        r2 = p.replan()  # from the last planned start
        want = sp_dijkstra(graph.to_csr_matrix(p.costs), indices=[p.start])[0, goal]
        assert r2.normalized_cost == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("name", ALL)
def test_no_path_error_on_disconnected_graph(name):
    rc = [(0, 0), (0, 1), (0, 5), (0, 6)]
    xy = np.array([[0, 0], [5, 0], [25, 0], [30, 0]], float)
    graph = WaypointGraph.from_edges(rc, xy, [0, 1, 2, 3], [1, 0, 3, 2])
    v = np.full(graph.n_edges, 2.0)
    cm = CostMap(v, to_delays(v), ("t",), 1)
    p = make_planner(name, graph, cm)
    with pytest.raises(NoPathError):
        p.plan(0, 3)
    assert p.plan(0, 1).nodes == [0, 1]
    if hasattr(p, "plan_many"):
        b = p.plan_many([0, 0], [3, 1])
        assert list(b.found) == [False, True]


def test_registry_lists_all_planners():
    assert set(ALL) <= set(available())
