"""The benchmark's own correctness: every timed SWP result equals the peers' optimum on small
instances of each case's generator (no timing assertions)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from spikenav.bench import cases, peers
from spikenav.bench.context import load_park
from spikenav.bench.grids import cost_grid, grid_csr
from spikenav.bench.kernels import all_pairs_metrics
from spikenav.core.graph import WaypointGraph
from spikenav.swp.event import engine


@pytest.fixture(scope="module")
def grid50():
    return cost_grid(50, 50, 10, seed=1)


def test_grid_csr_matches_waypoint_graph():
    ip, ind, _ = grid_csr(6, 7)
    g = WaypointGraph.grid(6, 7, 5.0)
    np.testing.assert_array_equal(ip, g.indptr)
    np.testing.assert_array_equal(ind, g.indices)


def test_big_wave_equals_scipy(grid50):
    G = grid50
    pq = engine.PathQuery(G.indptr, G.indices, G.delays)
    for src in (0, G.n_nodes - 1, 1234):
        pq.wave(src)
        np.testing.assert_array_equal(pq.workspace.t_first, dijkstra(G.csr_matrix(), indices=src).astype(np.int64))
    t, _ = engine.full_wave(G.indptr, G.indices, G.delays, 0)
    np.testing.assert_array_equal(t, dijkstra(G.csr_matrix(), indices=0).astype(np.int64))


def test_big_query_equals_peers(grid50):
    G, pq, s, t = cases.big_query_problem(50, seed=1)
    path = pq(s, t)
    ours = cases.path_cost_cells(G.cost, np.column_stack(np.divmod(path, 50)))
    assert ours == int(dijkstra(G.csr_matrix(), indices=s)[t])
    assert path[0] == s and path[-1] == t
    rc = np.column_stack(np.divmod(path, 50))
    assert np.all(np.abs(np.diff(rc, axis=0)).max(axis=1) == 1)  # 8-neighbour steps
    astar = peers.load("pyastar2d")
    if astar is not None:
        cells = peers.astar_path(astar, G.cost.astype(np.float32), (0, 0), (49, 49))
        assert cases.path_cost_cells(G.cost, cells) == ours
    sk = peers.load("skimage")
    if sk is not None:
        cum, tb = peers.mcp_query(peers.mcp_solver(sk, G.cost.astype(float)), (0, 0), (49, 49))
        assert round(cum - G.cost[0, 0]) == ours
        assert cases.path_cost_cells(G.cost, np.array(tb)) == ours


def test_pyastar2d_does_not_scale_diagonals():
    astar = peers.load("pyastar2d")
    if astar is None:
        pytest.skip("pyastar2d not installed")
    # diagonal into a cell of cost 5 (5, or 7.07 if scaled) vs cardinal detour 1 + 5 = 6
    w = np.array([[1, 1, 9], [9, 5, 9], [9, 9, 9]], np.float32)
    assert peers.astar_path(astar, w, (0, 0), (1, 1)).tolist() == [[0, 0], [1, 1]]


def test_mcp_counts_target_cells_and_start():
    sk = peers.load("skimage")
    if sk is None:
        pytest.skip("scikit-image not installed")
    c = np.array([[2.0, 1.0], [1.0, 7.0]])
    cum, _ = peers.mcp_query(peers.mcp_solver(sk, c), (0, 0), (1, 1))
    assert cum == 2.0 + 7.0  # start cell + the cell entered; the diagonal is not scaled


def _park(tmp_path, monkeypatch):
    monkeypatch.setenv("SPIKENAV_SHARED", str(tmp_path / "absent"))
    monkeypatch.setenv("SPIKENAV_DATA", str(tmp_path / "absent-fetched"))
    park = load_park(seed=3)
    assert "generated" in park["source"]
    return park


def test_park_query_equals_scipy_and_planner(tmp_path, monkeypatch):
    park = _park(tmp_path, monkeypatch)
    g, cm = park["graph"], park["costmap"]
    pq = engine.PathQuery(g.indptr, g.indices, cm.delays, g.edge_length_m)
    planner = park["model"].planner("swp")
    M = g.to_csr_matrix(cm.delays)
    for s, t in park["pairs"][:150]:
        assert g.grid_distance(s, t) >= 2
        path = pq(s, t)
        assert int(cm.delays[g.path_edges(path)].sum()) == int(dijkstra(M, indices=s)[t])
        np.testing.assert_array_equal(path, planner.plan_nodes(s, t))
        np.testing.assert_array_equal(pq.workspace.parent[t], planner.spike_wave(s, t)[3][t])


def test_table2_kernel_equals_per_pair_queries(tmp_path, monkeypatch):
    park = _park(tmp_path, monkeypatch)
    g, cm = park["graph"], park["costmap"]
    res = all_pairs_metrics(g.indptr, g.indices, cm.delays, g.edge_length_m, cm.values, g.rowcol, 2)
    n = g.n_nodes
    src, dst = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    expected = g.grid_distance(src.ravel(), dst.ravel()).reshape(n, n) >= 2
    np.testing.assert_array_equal(res["hops"] >= 0, expected)
    dist = dijkstra(g.to_csr_matrix(cm.delays))
    np.testing.assert_array_equal(res["delay"][expected], dist[expected].astype(np.int64))
    pq = engine.PathQuery(g.indptr, g.indices, cm.delays, g.edge_length_m)
    rng = np.random.default_rng(0)
    for s, t in zip(rng.integers(0, n, 60), rng.integers(0, n, 60)):
        if not expected[s, t]:
            continue
        e = g.path_edges(pq(int(s), int(t)))
        assert res["length"][s, t] == pytest.approx(g.edge_length_m[e].sum())
        assert res["cost"][s, t] == pytest.approx(cm.values[e].sum())
    assert res["pairs"] == int(expected.sum())


def test_reference_dynamics_on_park_equal_scipy(tmp_path, monkeypatch):
    from spikenav.swp import dynamics

    park = _park(tmp_path, monkeypatch)
    g, cm = park["graph"], park["costmap"]
    M = g.to_csr_matrix(cm.delays)
    for s, t in park["pairs"][:20]:
        table = dynamics.simulate(g.indptr, g.indices, cm.delays, s, t)
        assert table.first_spike[t] == dijkstra(M, indices=s)[t]


def test_path_query_no_path_and_trivial():
    from spikenav.core.errors import NoPathError

    g = WaypointGraph.grid(1, 5, 5.0, removed=[(0, 2)])
    pq = engine.PathQuery(g.indptr, g.indices, np.full(g.n_edges, 3))
    with pytest.raises(NoPathError):
        pq(0, g.node((0, 4)))
    assert pq(0, 0).tolist() == [0]
    assert pq(0, 1).tolist() == [0, 1]


def test_memory_child_does_not_count_the_parent():
    """The memory case's peak is the child's own: Linux carries the parent's peak RSS over
    fork/exec into the child's ru_maxrss, so a big benchmark process must not show up in it."""
    from pathlib import Path

    if not Path("/proc/self/status").exists():
        pytest.skip("needs /proc (Linux)")
    ballast = np.ones(50_000_000)  # 400 MB resident in this (parent) process
    r = cases._child_rss(30, 0, "ours")
    assert r["measure"] == "VmHWM"
    assert r["peak_kb"] < 350 * 1024, r  # a small child, far below the parent's ballast
    assert ballast[-1] == 1.0
