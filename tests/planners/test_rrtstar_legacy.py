"""The released RRT* (``rrtstar_legacy``) against a plain-Python implementation of the same rules.

The reference below is written from ``../shared/README.md`` ("Behaviour of the released RRT*")
with Python lists and dicts, independently of the numba kernel; it only shares the random
stream's definition (splitmix64 keyed per pair), so the same seed gives the same draws and
therefore must give the same path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spikenav.core.errors import NoPathError
from spikenav.core.layers import CostLayers
from spikenav.model import Model
from spikenav.planners import make_planner

M64 = (1 << 64) - 1


def splitmix(state: int) -> tuple[int, int]:
    state = (state + 0x9E3779B97F4A7C15) & M64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return state, z ^ (z >> 31)


def reference_rrt(graph, cost, start, goal, key):
    """The README's six rules, literally, with Python containers."""
    rc = [tuple(map(float, graph.rowcol[i])) for i in range(graph.n_nodes)]
    nbrs = {u: [int(v) for v in graph.indices[graph.indptr[u] : graph.indptr[u + 1]]] for u in range(graph.n_nodes)}
    edge = {}
    for u in range(graph.n_nodes):
        for k in range(graph.indptr[u], graph.indptr[u + 1]):
            edge[(u, int(graph.indices[k]))] = float(cost[k])
    dist = lambda a, b: math.hypot(rc[a][0] - rc[b][0], rc[a][1] - rc[b][1])  # noqa: E731
    tree = [start]  # in order of addition
    parent = {start: None}
    g = {start: 0.0}
    candidates = [v for v in range(graph.n_nodes) if v != start]
    state = key
    for _ in range(100_000):
        state, r = splitmix(state)
        u = (r >> 11) * 2.0**-53
        smp = candidates[int(u * len(candidates))]
        near = min(tree, key=lambda t: dist(smp, t))  # min keeps the first (earliest added) on ties
        options = [w for w in nbrs[near] if w in candidates]
        if not options:
            continue
        new = min(options, key=lambda w: dist(smp, w))  # first in neighbour order on ties
        for w in nbrs[new]:  # choose
            if w in candidates and w != new and (near, w) in edge and edge[(near, w)] < edge[(near, new)]:
                new = w
        parent[new] = near
        g[new] = g[near] + edge[(near, new)]
        for w in nbrs[new]:  # rewire (only the new node moves)
            if w in g and w != new and (w, new) in edge and g[w] + edge[(w, new)] < g[new]:
                g[new] = g[w] + edge[(w, new)]
                parent[new] = w
        candidates.remove(new)
        tree.append(new)
        if new == goal:
            path = [goal]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return path[::-1]
    raise AssertionError("reference did not finish")


def _model(seed=3, rows=9, cols=11):
    from tests.conftest import random_grid_graph

    rng = np.random.default_rng(seed)
    graph = random_grid_graph(rng, rows, cols, p_remove=0.12)
    layers = CostLayers(graph.n_edges, ("current", "obstacle", "slope", "blocked"))
    for name in ("current", "obstacle", "slope"):
        layers[name] = rng.uniform(1, 10, graph.n_edges)
    return Model(graph, layers)


def _connected_pairs(graph, k, rng):
    from scipy.sparse.csgraph import connected_components

    _, lab = connected_components(graph.to_csr_matrix(np.ones(graph.n_edges)), directed=False)
    out = []
    while len(out) < k:
        s, t = (int(x) for x in rng.integers(0, graph.n_nodes, 2))
        if s != t and lab[s] == lab[t]:
            out.append((s, t))
    return out


@pytest.mark.parametrize("seed", [0, 7])
def test_same_paths_as_plain_python(seed):
    model = _model()
    cm = model.costmap()
    planner = make_planner("rrtstar_legacy", model.graph, cm, seed=seed)
    pairs = _connected_pairs(model.graph, 40, np.random.default_rng(seed))
    for s, t in pairs:
        ref = reference_rrt(model.graph, cm.values, s, t, planner.pair_key(s, t))
        assert planner.plan_nodes(s, t).tolist() == ref
    batch = planner.plan_many([p[0] for p in pairs], [p[1] for p in pairs])
    assert [batch[q].tolist() for q in range(len(pairs))] == [planner.plan_nodes(s, t).tolist() for s, t in pairs]


def test_same_as_plain_python_on_the_authors_map(aldrich_model):
    cm = aldrich_model.costmap(["current", "obstacle", "slope", "blocked"])
    planner = make_planner("rrtstar_legacy", aldrich_model.graph, cm, seed=1)
    for s, t in _connected_pairs(aldrich_model.graph, 25, np.random.default_rng(1)):
        assert planner.plan_nodes(s, t).tolist() == reference_rrt(
            aldrich_model.graph, cm.values, s, t, planner.pair_key(s, t)
        )


def test_seeded_and_seed_dependent():
    model = _model(5)
    cm = model.costmap()
    pairs = _connected_pairs(model.graph, 60, np.random.default_rng(2))
    S, G = [p[0] for p in pairs], [p[1] for p in pairs]
    a = make_planner("rrtstar_legacy", model.graph, cm, seed=4).plan_many(S, G)
    b = make_planner("rrtstar_legacy", model.graph, cm, seed=4).plan_many(S, G)
    c = make_planner("rrtstar_legacy", model.graph, cm, seed=5).plan_many(S, G)
    assert np.array_equal(a.flat, b.flat) and np.array_equal(a.offsets, b.offsets)
    assert not (np.array_equal(a.offsets, c.offsets) and np.array_equal(a.flat, c.flat))
    for q, (s, t) in enumerate(pairs):  # every path is a walk on the graph from start to goal
        p = a[q].tolist()
        assert p[0] == s and p[-1] == t
        model.graph.path_edges(p)


def test_unreachable_goal_raises():
    from spikenav.core.graph import WaypointGraph

    graph = WaypointGraph.grid(3, 5, 5.0, removed=[(0, 2), (1, 2), (2, 2)])
    model = Model(graph)
    planner = make_planner("rrtstar_legacy", graph, model.costmap())
    with pytest.raises(NoPathError):
        planner.plan(graph.node((0, 0)), graph.node((0, 4)))
    batch = planner.plan_many([graph.node((0, 0))], [graph.node((0, 4))])
    assert not batch.found[0]
