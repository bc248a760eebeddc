"""Table II evaluation, statistics, and the paper's numbers on the authors' map."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from scipy import stats as sps

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap, to_delays
from spikenav.paper import stats
from spikenav.paper.evaluation import all_pairs, evaluate_pairs, reproduce_table2

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
FIXED = SHARED / "data" / "aldrich" / "fixed_wgts.pkl"


def small_map(seed=0):
    rng = np.random.default_rng(seed)
    # a 4x4 map with three intraversable cells keeps the brute force (all simple paths) fast
    graph = WaypointGraph.grid(4, 4, 5.0, removed=[(1, 1), (2, 2), (0, 3)])
    v = rng.uniform(1, 10, graph.n_edges)
    return graph, CostMap(v, to_delays(v), ("t",), 1)


def test_table2_small_map_equals_brute_force():
    graph, cm = small_map()
    G = nx.DiGraph()
    for e in range(graph.n_edges):
        G.add_edge(int(graph.edge_src[e]), int(graph.indices[e]), v=cm.values[e], d=int(cm.delays[e]))
    S_, G_ = all_pairs(graph, 2)
    best_v, best_d = [], []
    for s, g in zip(S_, G_):
        bv, bd = np.inf, np.inf
        for p in nx.all_simple_paths(G, int(s), int(g)):
            es = list(zip(p[:-1], p[1:]))
            bv = min(bv, sum(G.edges[e]["v"] for e in es))
            bd = min(bd, sum(G.edges[e]["d"] for e in es))
        best_v.append(bv)
        best_d.append(bd)
    res = evaluate_pairs(
        graph, cm, planners=["swp", "astar", "astar_admissible", "astar_legacy", "rrtstar", "naive", "dstar_lite"]
    )
    assert res["_meta"]["n_pairs"] == len(S_)
    assert res["dijkstra"]["normalized_cost"] == pytest.approx(np.mean(best_v), rel=1e-12)
    assert res["astar_admissible"]["normalized_cost"] == pytest.approx(np.mean(best_v), rel=1e-12)
    assert res["dstar_lite"]["normalized_cost"] == pytest.approx(np.mean(best_v), rel=1e-12)
    assert res["swp"]["delay_cost"] == pytest.approx(np.mean(best_d), rel=1e-12)
    for k in ("astar", "astar_legacy", "rrtstar", "naive", "swp"):
        assert res[k]["normalized_cost"] >= res["dijkstra"]["normalized_cost"] - 1e-9
        assert res[k]["n"] == len(S_)
        assert len(res[k]["per_pair"]["length_m"]) == len(S_)
    assert res["naive"]["length_m"] <= min(res[k]["length_m"] for k in res if not k.startswith("_")) + 1e-9
    assert res["swp"]["p_value"] is None
    # p-values: paired t-test against the SWP, Bonferroni over the 7 other planners
    ncomp = 7
    for k in ("astar", "rrtstar", "naive"):
        for m in ("length_m", "normalized_cost"):
            a, b = res["swp"]["per_pair"][m], res[k]["per_pair"][m]
            if np.all(a == b):
                continue
            want = min(1.0, sps.ttest_rel(b, a).pvalue * ncomp)
            assert res[k]["p_values"][m] == pytest.approx(want, rel=1e-9)
        assert res[k]["p_value"] == res[k]["p_values"]["normalized_cost"]


def test_stats_match_scipy():
    rng = np.random.default_rng(0)
    a = rng.normal(10, 2, 200)
    b = a + rng.normal(0.3, 1, 200)
    r = stats.ttest_vs(a, b, n_comparisons=3)
    ref = sps.ttest_rel(b, a)
    assert r["t"] == pytest.approx(ref.statistic) and r["p"] == pytest.approx(ref.pvalue)
    assert r["p_value"] == pytest.approx(min(1.0, 3 * ref.pvalue))
    c = rng.normal(10.5, 3, 37)
    r = stats.ttest_vs(a, c, n_comparisons=2, paired=False)
    ref = sps.ttest_ind(c, a, equal_var=False)
    assert r["p"] == pytest.approx(ref.pvalue) and r["p_value"] == pytest.approx(min(1, 2 * ref.pvalue))
    assert stats.bonferroni(0.4, 3) == 1.0 and stats.bonferroni(0.01, 3) == pytest.approx(0.03)
    with pytest.raises(ValueError):
        stats.bonferroni(0.1, 0)
    m, lo, hi = stats.confidence_interval(a, 0.99)
    half = sps.t.ppf(0.995, len(a) - 1) * a.std(ddof=1) / np.sqrt(len(a))
    assert (m, lo, hi) == pytest.approx((a.mean(), a.mean() - half, a.mean() + half))


def test_cost_vs_distance():
    rng = np.random.default_rng(1)
    L = rng.uniform(10, 80, 500)
    costs = {"x": L * 0.4 + rng.normal(0, 1, 500), "y": L * 0.5}
    out = stats.cost_vs_distance(L, costs, [10, 40, 70])
    assert out["n"] == [500, int((L >= 40).sum()), int((L >= 70).sum())]
    assert out["x"]["mean"][1] == pytest.approx(costs["x"][L >= 40].mean())
    assert all(lo <= m <= hi for m, lo, hi in zip(out["y"]["mean"], out["y"]["low"], out["y"]["high"]))
    json.dumps(out)


@pytest.fixture(scope="module")
def aldrich():
    if not FIXED.exists():
        pytest.skip(f"../shared not present ({FIXED} missing): the authors' data is not in this checkout")
    import spikenav

    return spikenav.import_legacy(FIXED)


def test_paper_table2_astar_and_naive_rows(aldrich):
    res = reproduce_table2(aldrich, rrt_seeds=1)
    json.dumps(res)
    assert res["_meta"]["n_pairs"] == 57086
    assert res["astar"]["planner"] == "astar_legacy" and res["astar_textbook"]["planner"] == "astar"
    for key, (L, C) in {"astar": (51.73, 19.55), "naive": (47.73, 21.85), "swp": (50.91, 19.36)}.items():
        assert round(res[key]["length_m"], 2) == L, key
        assert round(res[key]["normalized_cost"], 2) == C, key
        assert (res[key]["paper"]["length_m"], res[key]["paper"]["normalized_cost"]) == (L, C)
    opt = res["dijkstra"]["normalized_cost"]
    for key in ("astar_admissible", "dstar_lite"):
        assert res[key]["normalized_cost"] == pytest.approx(opt, rel=1e-12)
    for key in ("astar", "astar_textbook", "rrtstar", "swp", "naive"):
        assert res[key]["normalized_cost"] >= opt
    assert 50 < res["rrtstar"]["length_m"] < 65


def test_cost_vs_distance_single_curve_defaults():
    rng = np.random.default_rng(2)
    L = rng.uniform(10, 80, 300)
    c = L * 0.4
    out = stats.cost_vs_distance(L, c, confidence=0.95)
    assert out["level"] == 0.95 and len(out["x"]) == len(out["mean"]) == len(out["lo"]) == len(out["hi"]) > 5
    assert out["mean"][0] == pytest.approx(c.mean())
