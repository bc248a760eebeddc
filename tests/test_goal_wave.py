"""The goal-directed spike wave (A* as a first-spike wave) and metric grid costs, against scipy."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from spikenav.core.errors import NoPathError
from spikenav.core.layers import CostLayers
from spikenav.formats.nav2.gridmodel import grid_graph
from spikenav.formats.nav2.metric import METRIC_DELAY_UNITS
from spikenav.model import Model
from spikenav.swp.grid.goal import GoalLayout, GoalPlan, GoalQuery, goal_layout


def _model(keep, cost, resolution=0.05, metric=True):
    g = grid_graph(keep, resolution, (1.0, -2.0, 0.3))
    layers = CostLayers(g.n_edges, ())
    layers.add("occupancy", cost[g.rowcol[g.indices, 0], g.rowcol[g.indices, 1]].astype(np.float64))
    return Model(g, layers, meta={"costs": "metric"} if metric else {})


def _random_map(rng, rows, cols, p_wall, levels):
    keep = rng.random((rows, cols)) >= p_wall
    cost = rng.choice(np.asarray(levels, np.float64), size=(rows, cols))
    return keep, cost


def _scipy(model, s, layers=None):
    cm = model.costmap(layers)
    M = model.graph.to_csr_matrix(cm.delays)
    F = model.graph.to_csr_matrix(cm.values)
    return dijkstra(M, indices=s), dijkstra(F, indices=s)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    rows=st.integers(2, 24),
    cols=st.integers(2, 24),
    p_wall=st.sampled_from([0.0, 0.1, 0.3]),
    varied=st.booleans(),
    metric=st.booleans(),
    heuristic=st.sampled_from([None, True, False]),
)
def test_goal_wave_route_cost_is_scipys(seed, rows, cols, p_wall, varied, metric, heuristic):
    rng = np.random.default_rng(seed)
    keep, cost = _random_map(rng, rows, cols, p_wall, [1.0, 2.5, 4.0, 7.3, 10.0] if varied else [1.0])
    if keep.sum() < 2:
        return
    model = _model(keep, cost, metric=metric)
    cm = model.costmap(None)
    layout = goal_layout(model.graph, cm.delays)
    assert layout is not None
    gq = GoalQuery(layout, heuristic=heuristic)
    n = model.graph.n_nodes
    s = int(rng.integers(n))
    dist, _ = _scipy(model, s)
    for g in rng.integers(0, n, size=4):
        g = int(g)
        if g == s:
            continue
        if not np.isfinite(dist[g]):
            with pytest.raises(NoPathError):
                gq(s, g)
            continue
        nodes = gq(s, g)
        assert nodes[0] == s and nodes[-1] == g
        edges = model.graph.path_edges(nodes.tolist())  # raises if a step is not an edge
        assert int(cm.delays[edges].sum()) == int(dist[g]) == gq.last[0]


def test_metric_plan_is_within_one_percent_of_the_float_optimum():
    rng = np.random.default_rng(7)
    for levels in ([1.0], [1.0, 1.3, 2.0, 5.5, 10.0], list(np.linspace(1, 10, 37))):
        keep, cost = _random_map(rng, 90, 80, 0.15, levels)
        keep[0, 0] = keep[-1, -1] = True
        model = _model(keep, cost)
        s, g = model.node((0, 0)), model.node((89, 79))
        dist, fdist = _scipy(model, s)
        if not np.isfinite(dist[g]):
            continue
        res = model.plan((0, 0), (89, 79))
        assert res.delay_cost == int(dist[g])
        assert fdist[g] * (1 - 1e-9) <= res.normalized_cost <= 1.01 * fdist[g]


def test_metric_costs_are_length_times_cell_cost():
    keep = np.ones((3, 3), bool)
    cost = np.arange(1, 10, dtype=np.float64).reshape(3, 3)
    model = _model(keep, cost, resolution=0.05)
    cm = model.costmap(None)
    g = model.graph
    c = 1 + 9 * (cost - 1) / 8  # the single layer, rescaled to [1, 10] as every combination is
    for e in range(g.n_edges):
        (r0, c0), (r1, c1) = g.rowcol[g.edge_src[e]], g.rowcol[g.indices[e]]
        f = np.sqrt(2.0) if r0 != r1 and c0 != c1 else 1.0
        assert cm.values[e] == pytest.approx(0.05 * f * c[r1, c1])
        assert cm.delays[e] == max(1, round(METRIC_DELAY_UNITS * f * c[r1, c1]))
    assert _model(keep, cost, metric=False).costmap(None).values.max() == pytest.approx(10.0)  # cell costs kept


def test_model_plan_uses_the_goal_directed_wave_on_large_metric_maps():
    rng = np.random.default_rng(3)
    keep, cost = _random_map(rng, 100, 100, 0.1, [1.0, 3.0, 9.0])
    keep[0, 0] = keep[-1, -1] = True
    model = _model(keep, cost)
    res = model.plan((0, 0), (99, 99))
    assert isinstance(model._fast_default, GoalPlan)
    assert res.first_spike is None and res.spikes > 0 and res.synaptic_events > 0
    dist, _ = _scipy(model, model.node((0, 0)))
    assert res.delay_cost == res.steps == int(dist[model.node((99, 99))])
    edges = model.graph.path_edges(res.nodes)  # the route's own delays and costs sum to what it reports
    cm = model.costmap(None)
    assert int(cm.delays[edges].sum()) == res.delay_cost and float(cm.values[edges].sum()) == res.normalized_cost
    assert res.length_m == pytest.approx(
        float(np.linalg.norm(np.diff(model.graph.xy[res.nodes], axis=0), axis=1).sum())
    )
    # the full wave on the same delays (the SWP planner) finds the same optimum and fires more neurons
    full = model.planner("swp").plan(model.node((0, 0)), model.node((99, 99)))
    assert full.delay_cost == res.delay_cost and full.spikes >= res.spikes
    with model.layers.edit() as v:  # a changed model is planned on its new costs
        v[:] = np.clip(v * 1.5, 1, 10)
    res2 = model.plan((0, 0), (99, 99))
    assert res2.delay_cost == int(_scipy(model, model.node((0, 0)))[0][model.node((99, 99))])


def test_full_grid_layout_from_cell_costs_matches_the_model():
    rng = np.random.default_rng(5)
    cost = rng.integers(1, 11, size=(40, 50)).astype(np.float64)
    model = _model(np.ones(cost.shape, bool), cost, resolution=1.0)
    gq = GoalQuery(GoalLayout.from_cell_costs(1 + 9 * (cost - 1) / 9, METRIC_DELAY_UNITS))
    dist, _ = _scipy(model, 0)
    nodes = gq(0, cost.size - 1)
    assert gq.last[0] == int(dist[-1]) and nodes[0] == 0 and nodes[-1] == cost.size - 1


def test_non_grid_graph_has_no_goal_layout():
    model = Model.grid(5, 5)
    g = model.graph
    assert goal_layout(g, np.ones(g.n_edges - 1, np.int64)) is None


def _octile(model, layout, a, b):
    (r0, c0), (r1, c1) = model.graph.rowcol[a], model.graph.rowcol[b]
    dr, dc = abs(int(r0) - int(r1)), abs(int(c0) - int(c1))
    return layout.s * (max(dr, dc) - min(dr, dc)) + layout.dg * min(dr, dc)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    rows=st.integers(2, 20),
    cols=st.integers(2, 20),
    p_wall=st.sampled_from([0.0, 0.2]),
    heuristic=st.booleans(),
)
def test_goal_wave_spikes_and_events_follow_scipys_times(seed, rows, cols, p_wall, heuristic):
    """Spikes and synaptic events from first-spike times computed by scipy on the reduced delays:
    the neurons before the goal's (reduced) time fire and deliver, and the deliveries arriving
    by then count; the neurons at the goal's own time may or may not fire first (a window's order
    is free), which bounds the count from both sides (exact without heuristic: delays >= 1)."""
    rng = np.random.default_rng(seed)
    keep, cost = _random_map(rng, rows, cols, p_wall, [1.0, 2.0, 3.0, 7.0])
    if keep.sum() < 2:
        return
    model = _model(keep, cost, metric=False)  # integer cell costs: least delay 1, windows of one step
    cm = model.costmap(None)
    layout = goal_layout(model.graph, cm.delays)
    gq = GoalQuery(layout, heuristic=heuristic)
    assert gq.shift == 0
    g = model.graph
    n = g.n_nodes
    s, goal = (int(v) for v in rng.integers(0, n, size=2))
    dist, _ = _scipy(model, s)
    if s == goal or not np.isfinite(dist[goal]):
        return
    gq(s, goal)
    h = np.array([_octile(model, layout, v, goal) if heuristic else 0 for v in range(n)])
    reduced = dist + h - h[s]  # first-spike times of the reduced wave
    G = reduced[goal]
    src, dst = g.edge_src, g.indices
    arrive = reduced[src] + cm.delays + h[dst] - h[src]
    before = (reduced[src] < G) & (arrive <= G)
    at_goal_time = (reduced[src] == G) & (arrive == G) & (src != goal)
    _, spikes, events = gq.last
    assert np.count_nonzero(reduced < G) + 1 <= spikes <= np.count_nonzero(reduced <= G)
    assert int(before.sum()) <= events <= int(before.sum() + at_goal_time.sum())
    if not heuristic:
        assert spikes == np.count_nonzero(reduced <= G) and events == int(before.sum())
