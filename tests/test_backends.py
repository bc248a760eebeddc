"""SWP backends (engine, reference) and the neuromorphic counts; A*'s edge-relaxation counter.

Counts are checked against their definition (:mod:`spikenav.swp.neurocost`) evaluated on
scipy's Dijkstra times, and between backends that measure them in different ways (the
reference dynamics count Eq. 3 deliveries step by step; the engine derives them).
"""

from __future__ import annotations

import heapq
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from spikenav import Model, NoPathError
from spikenav.cli.main import main
from spikenav.planners.base import PlannerError
from spikenav.swp import backends, dynamics


def random_model(seed: int, max_side: int = 7) -> Model:
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(2, max_side + 1)), int(rng.integers(2, max_side + 1))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < 0.15][: len(cells) - 2]
    m = Model.grid(rows, cols, removed=removed)
    m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    return m


def counts_from_dijkstra(model: Model, delays, s: int, g: int) -> tuple[int, int, int]:
    """(goal_time, spikes, synaptic events) from the definition, on scipy's least delays."""
    gr = model.graph
    dist = dijkstra(gr.to_csr_matrix(delays), directed=True, indices=s)
    T = dist[g]
    spikes = int(np.count_nonzero(dist <= T))
    t_src = dist[gr.edge_src]
    events = int(np.count_nonzero(np.isfinite(t_src) & (t_src + delays <= T)))
    return int(T), spikes, events


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.data())
def test_engine_and_reference_agree_with_the_definition(seed, data):
    model = random_model(seed)
    n = model.graph.n_nodes
    s = data.draw(st.integers(0, n - 1))
    g = data.draw(st.integers(0, n - 1).filter(lambda v: v != s))  # start = goal is refused (QueryError)
    delays = model.costmap().delays
    dist = dijkstra(model.graph.to_csr_matrix(delays), directed=True, indices=s)
    if not np.isfinite(dist[g]):
        for b in ("engine", "reference"):
            with pytest.raises(NoPathError):
                model.plan(s, g, backend=b)
        return
    T, spikes, events = counts_from_dijkstra(model, delays, s, g)
    res = {b: model.plan(s, g, backend=b) for b in ("engine", "reference")}
    for b, r in res.items():
        assert (r.steps, r.spikes, r.synaptic_events) == (T, spikes, events), b
        assert r.spikes_emitted == r.spikes
        fired = dist <= T
        np.testing.assert_array_equal(r.first_spike[fired], dist[fired].astype(np.int64))
        assert np.all(r.first_spike[~fired] == -1)
    assert res["engine"].nodes == res["reference"].nodes
    assert res["engine"].delay_cost == T


def test_reference_counts_deliveries_literally():
    # A line 0-1-2 with delays 1: spikes at 0,1,2; deliveries 0->1 (t=1), 1->0 and 1->2 (t=2).
    m = Model.grid(1, 3)
    table = dynamics.simulate(
        m.graph.indptr, m.graph.indices, np.ones(m.graph.n_edges, np.int64), 0, 2, beta=backends.FIRE_ONCE_BETA
    )
    assert (table.goal_time, table.n_spikes, table.synaptic_events) == (2, 3, 3)
    r = m.plan((0, 0), (0, 2), backend="reference")
    assert (r.spikes, r.synaptic_events) == (3, 3)


def test_start_equals_goal():
    # The API refuses the query; the wave itself, asked directly, is the start's lone spike.
    from spikenav.core.errors import QueryError
    from spikenav.swp.backends import run_wave

    m = random_model(1)
    g = m.graph
    for b in ("engine", "reference"):
        with pytest.raises(QueryError):
            m.plan(0, 0, backend=b)
        w = run_wave(b, g.indptr, g.indices, m.costmap().delays, 0, 0)
        assert (w.goal_time, w.spikes_emitted, w.synaptic_events) == (0, 1, 0)
        assert w.first_spike[0] == 0 and np.all(w.first_spike[1:] == -1)


def test_legacy_readout_is_the_same_on_every_backend():
    m = random_model(4)
    n = m.graph.n_nodes
    for s, g in [(0, n - 1), (n - 1, 0), (1, n // 2)]:
        paths = {b: m.plan(s, g, backend=b, readout="legacy").nodes for b in ("engine", "reference")}
        assert paths["engine"] == paths["reference"]


def test_bad_backend_choices():
    m = random_model(2)
    with pytest.raises(PlannerError, match="unknown SWP backend"):
        m.plan(0, 1, backend="loihi")
    with pytest.raises(PlannerError, match="has no backends"):
        m.plan(0, 1, planner="astar", backend="reference")


def textbook_astar(model: Model, s: int, g: int):
    """Python A* (Euclidean grid heuristic, closed set, heap ties to the lower id): path, relaxations."""
    gr, cost = model.graph, model.costmap().values
    rc = gr.rowcol.astype(float)
    h = lambda v: float(np.hypot(*(rc[v] - rc[g])))  # noqa: E731
    gs = {s: 0.0}
    parent = {s: -1}
    closed = set()
    heap = [(h(s), s)]
    relaxations = 0
    while heap:
        _, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        if u == g:
            break
        for k in range(gr.indptr[u], gr.indptr[u + 1]):
            v = int(gr.indices[k])
            if v in closed:
                continue
            relaxations += 1
            ng = gs[u] + cost[k]
            if ng < gs.get(v, np.inf):
                gs[v], parent[v] = ng, u
                heapq.heappush(heap, (ng + h(v), v))
    path = [g]
    while path[-1] != s:
        path.append(parent[path[-1]])
    return path[::-1], relaxations


@pytest.mark.parametrize("seed", range(6))
def test_astar_counts_edge_relaxations(seed):
    m = random_model(seed)
    rng = np.random.default_rng(seed)
    n = m.graph.n_nodes
    dist = dijkstra(m.graph.to_csr_matrix(np.ones(m.graph.n_edges)), directed=True)
    for _ in range(5):
        s, g = (int(x) for x in rng.integers(0, n, 2))
        if s == g or not np.isfinite(dist[s, g]):
            continue
        want_path, want_relax = textbook_astar(m, s, g)
        r = m.plan(s, g, planner="astar")
        assert r.nodes == want_path
        assert r.edge_relaxations == want_relax > 0


def test_plan_json_reports_counts_and_backend(tmp_path, capsys):
    m = random_model(3)
    path = m.save(tmp_path / "m.npz")
    n = m.graph.n_nodes
    start, goal = m.graph.cell(0), m.graph.cell(n - 1)
    outs = {}
    for b in ("engine", "reference"):
        argv = [
            "plan",
            "--model",
            str(path),
            "--start",
            "%d,%d" % start,
            "--goal",
            "%d,%d" % goal,
            "--backend",
            b,
            "--json",
        ]
        try:
            assert main(argv) == 0
        except NoPathError:
            pytest.skip("random map disconnected")
        outs[b] = json.loads(capsys.readouterr().out)
    want = m.plan(start, goal)
    for b, out in outs.items():
        assert out["backend"] == b
        assert out["spikes_emitted"] == out["spikes"] == want.spikes
        assert out["synaptic_events"] == want.synaptic_events > 0
        assert out["path"] == [list(p) for p in want.path]
    assert (
        main(
            [
                "plan",
                "--model",
                str(path),
                "--start",
                "%d,%d" % start,
                "--goal",
                "%d,%d" % goal,
                "--planner",
                "astar",
                "--json",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["edge_relaxations"] > 0
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--model", str(path), "--start", "%d,%d" % start, "--goal", "%d,%d" % goal, "--backend", "nope"])
    assert exc.value.code == 2
