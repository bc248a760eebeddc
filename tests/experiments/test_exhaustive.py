"""Exhaustive per-source tree evaluation against the pair-by-pair Table II evaluation."""

from __future__ import annotations

import numpy as np
import pytest

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap, to_delays
from spikenav.paper.evaluation import PAPER_LAYERS, all_pairs, run_planner
from spikenav.paper.exhaustive import (
    TREE_PLANNERS,
    ExhaustiveError,
    chunk_rows,
    evaluate_exhaustive,
    map_arrays,
    merge_rows,
    synthetic_model,
)

KEYS = ("n", "length_m", "normalized_cost", "delay_cost", "length_m_sd", "normalized_cost_sd", "unreachable")


def disconnected_map(seed=0):
    # column 3 removed: two islands, so many pairs are unreachable
    rng = np.random.default_rng(seed)
    graph = WaypointGraph.grid(6, 7, 5.0, removed=[(r, 3) for r in range(6)] + [(0, 0), (4, 5)])
    v = rng.uniform(1, 10, graph.n_edges)
    return graph, CostMap(v, to_delays(v, 3), ("t",), 3)


def reference(graph, costmap, planner, min_grid_distance):
    """Trace every pair (run_planner), score it (PathBatch.score), then numpy statistics."""
    S, G = all_pairs(graph, min_grid_distance)
    batch = run_planner(graph, costmap, planner, S, G)
    sc = batch.score(graph, costmap)
    f = batch.found
    return (
        sc,
        f,
        {
            "n": int(f.sum()),
            "length_m": float(np.mean(sc["length_m"][f])),
            "normalized_cost": float(np.mean(sc["normalized_cost"][f])),
            "delay_cost": float(np.mean(sc["delay_cost"][f])),
            "length_m_sd": float(np.std(sc["length_m"][f], ddof=1)),
            "normalized_cost_sd": float(np.std(sc["normalized_cost"][f], ddof=1)),
            "unreachable": int((~f).sum()),
        },
    )


@pytest.mark.parametrize("planner", TREE_PLANNERS)
@pytest.mark.parametrize("mgd", [1, 2])
def test_tree_sums_equal_traced_and_scored_paths(planner, mgd):
    graph, costmap = disconnected_map()
    sc, found, ref = reference(graph, costmap, planner, mgd)
    got = evaluate_exhaustive(graph, costmap, [planner], min_grid_distance=mgd, chunk_size=5)[planner]
    assert got["n"] == ref["n"] and got["unreachable"] == ref["unreachable"] > 0
    for k in KEYS:
        assert got[k] == pytest.approx(ref[k], rel=1e-12), k
    # the per-source sums are sums of exactly the floats PathBatch.score gives for each pair
    S, G = all_pairs(graph, mgd)
    rows = chunk_rows(map_arrays(graph, costmap), planner, np.arange(graph.n_nodes), mgd)
    for s in range(graph.n_nodes):
        sel = (S == s) & found
        assert rows[s, 0] == sel.sum()
        assert rows[s, 2] == pytest.approx(float(np.sum(sc["normalized_cost"][sel])), rel=1e-13, abs=1e-12)


def test_totals_do_not_depend_on_chunking_or_order():
    model = synthetic_model(12, seed=4)
    cm = model.costmap(PAPER_LAYERS, 2)
    a = evaluate_exhaustive(model.graph, cm, chunk_size=1)
    b = evaluate_exhaustive(model.graph, cm, chunk_size=37)
    for p in TREE_PLANNERS:
        assert a[p] == b[p]  # bit-identical, not approximately
    rows = chunk_rows(map_arrays(model.graph, cm), "swp", np.arange(model.graph.n_nodes), 2)
    shuffled = rows[np.random.default_rng(0).permutation(len(rows))]
    assert merge_rows(shuffled) == merge_rows(rows) == a["swp"]


def test_dijkstra_is_the_optimum_and_swp_within_rounding():
    model = synthetic_model(10, seed=1)
    res = evaluate_exhaustive(model.graph, model.costmap(PAPER_LAYERS))
    assert res["dijkstra"]["normalized_cost"] <= res["swp"]["normalized_cost"] + 1e-12
    assert res["dijkstra"]["normalized_cost"] <= res["naive"]["normalized_cost"]
    assert res["naive"]["length_m"] <= res["swp"]["length_m"] + 1e-12
    assert res["_meta"]["n_pairs"] == len(all_pairs(model.graph, 2)[0])


def test_synthetic_model_is_seeded():
    a, b, c = synthetic_model(8, 3), synthetic_model(8, 3), synthetic_model(8, 4)
    assert np.array_equal(a.layers.values, b.layers.values)
    assert not np.array_equal(a.layers.values, c.layers.values)
    assert a.graph.n_nodes == 64 and a.layers.values.min() >= 1 and a.layers.values.max() <= 10


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"planners": ["astar"]}, "tree planners"),
        ({"planners": []}, "at least one"),
        ({"chunk_size": 0}, "chunk size"),
        ({"min_grid_distance": -1}, "distance"),
    ],
)
def test_bad_settings_raise_typed_errors(kwargs, match):
    graph, costmap = disconnected_map()
    with pytest.raises(ExhaustiveError, match=match):
        evaluate_exhaustive(graph, costmap, **{"planners": ["swp"], **kwargs})
    with pytest.raises(ExhaustiveError):
        synthetic_model(1)
