"""Table I equals a hand computation from the raw route records."""

from __future__ import annotations

import ast
import math
import warnings

import numpy as np
import pytest
from repro_helpers import record, shared, write_log, write_network_pickle

from spikenav.formats.authors.legacy import read_legacy_network
from spikenav.model import import_legacy
from spikenav.paper.table1_authors import reproduce_table1

PLANNER_FILES = {"rrtstar": "RRT", "astar": "astar", "swp": "spike"}


def hand_metrics(path, raw, include_start=False):
    """Independent arithmetic: the README's formulas over the raw records of one log."""
    lines = path.read_text().splitlines()
    wps = ast.literal_eval(lines[0])
    recs = ast.literal_eval(lines[1])
    if not include_start:
        recs = recs[1:]
    rc2k = {tuple(rc): k for k, rc in enumerate(raw["rowcol"].tolist())}
    ll = raw["latlon"]
    length = 0.0
    for a, b in zip(wps[:-1], wps[1:]):
        (la1, lo1), (la2, lo2) = (np.radians(ll[rc2k[tuple(a)]]), np.radians(ll[rc2k[tuple(b)]]))
        h = math.sin((la2 - la1) / 2) ** 2 + math.cos(la1) * math.cos(la2) * math.sin((lo2 - lo1) / 2) ** 2
        length += 2 * 6371000.0 * math.asin(math.sqrt(h))
    tot = raw["weights"][:, [0, 1, 4, 5]].sum(axis=1)
    resc = 1 + 9 * (tot - tot.min()) / (tot.max() - tot.min())
    edge = {(int(s), int(d)): float(v) for s, d, v in zip(raw["src"], raw["dst"], resc)}
    cost = sum(edge[(rc2k[tuple(a)], rc2k[tuple(b)])] for a, b in zip(wps[:-1], wps[1:]))
    s = [sum(r[i] for r in recs) for i in range(7)]
    return {
        "length_m": length,
        "normalized_cost": cost,
        "paper_current": s[1] / s[2] * s[0],
        "mean_current_A": s[2] / s[1],
        "charge_As": sum(r[0] * r[2] / r[1] for r in recs if r[1] > 0),
        "obstacle_pct": 100 * s[3] / s[4],
        "slope_deg": math.degrees(s[5] / s[6]),
    }


@pytest.mark.parametrize("include_start", [False, True])
def test_table1_on_released_routes_equals_hand_computation(include_start):
    net, routes = shared("fixed_wgts.pkl"), shared("routes")
    raw = read_legacy_network(net)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = reproduce_table1(import_legacy(net), routes, include_start=include_start, variants=False)
    assert set(t) == {"rrtstar", "astar", "swp", "_meta"}
    assert t["_meta"]["ignored_dirs"] == ["INCOMPLETE", "too_short"]
    route = next(r for r in t["_meta"]["routes"] if r["start"] == [0, 0] and r["goal"] == [11, 3])
    for key, prefix in PLANNER_FILES.items():
        want = hand_metrics(routes / f"{prefix}_0-0_11-3.txt", raw, include_start)
        for m, v in want.items():
            assert route[key][m] == pytest.approx(v, rel=1e-12), (key, m)
    assert t["_meta"]["settings"]["include_start_record"] is include_start


def test_default_table1_is_the_papers_table_to_two_decimals():
    """The released analysis (start record kept, ttest_ind, Bonferroni x2) gives the printed Table I.

    The one known exception: RRT* length 60.25 against the printed 60.23.
    """
    from spikenav.paper import published as paper
    from spikenav.paper.table1_authors import PAPER_COLUMNS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = reproduce_table1(import_legacy(shared("fixed_wgts.pkl")), shared("routes"))
    for k in PLANNER_FILES:
        assert t[k]["n"] == paper.TABLE1_N_ROUTES == 25
        for m in PAPER_COLUMNS:
            want = 60.25 if (k, m) == ("rrtstar", "length_m") else paper.TABLE1[k][m]
            assert round(t[k][m], 2) == pytest.approx(want, abs=1e-9), (k, m, t[k][m])
        marks = sorted(m for m in t[k]["significant"] if m in PAPER_COLUMNS)
        assert marks == sorted(paper.TABLE1[k]["significant"]), k
    dropped = t["_meta"]["variants"]["start record dropped"]
    # The alternatives are the figures the issue quotes: they differ from the paper's.
    assert [round(dropped["rows"][k]["paper_current"], 2) for k in ("rrtstar", "astar", "swp")] == [
        462.01,
        359.97,
        376.74,
    ]
    paired = t["_meta"]["variants"]["paired tests"]
    assert any(d["planner"] == "astar" and d["column"] == "significant" for d in paired["differs"])


def test_table1_averages_routes_and_tests_with_bonferroni(tmp_path):
    from scipy import stats

    rng = np.random.default_rng(3)
    net = write_network_pickle(tmp_path / "net.pkl", 5, 5, weight=lambda r, c, r2, c2: list(1 + 9 * rng.random(6)))
    model = import_legacy(net)
    routes = tmp_path / "routes"
    routes.mkdir()
    pairs = {
        ((0, 0), (4, 4)): {
            "RRT": [(0, 0), (0, 1), (1, 2), (2, 3), (3, 4), (4, 4)],
            "astar": [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4)],
            "spike": [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4)],
        },
        ((0, 4), (4, 0)): {
            "RRT": [(0, 4), (1, 4), (2, 3), (3, 2), (3, 1), (4, 0)],
            "astar": [(0, 4), (1, 3), (2, 2), (3, 1), (4, 0)],
            "spike": [(0, 4), (1, 3), (2, 3), (3, 2), (4, 1), (4, 0)],
        },
        ((2, 0), (2, 4)): {
            "RRT": [(2, 0), (1, 1), (1, 2), (2, 3), (2, 4)],
            "astar": [(2, 0), (2, 1), (2, 2), (2, 3), (2, 4)],
            "spike": [(2, 0), (3, 1), (2, 2), (2, 3), (2, 4)],
        },
    }
    for (s, g), by in pairs.items():
        for prefix, wps in by.items():
            recs = [record(0.0, 0, 0.0, 0, 0, 0.0, 0)] + [
                record(
                    float(rng.uniform(5, 20)),
                    int(rng.integers(100, 400)),
                    float(rng.uniform(20, 90)),
                    int(rng.integers(0, 10)),
                    int(rng.integers(50, 200)),
                    float(rng.uniform(50, 300)),
                    int(rng.integers(500, 2000)),
                )
                for _ in wps[1:]
            ]
            write_log(routes, f"{prefix}_{s[0]}-{s[1]}_{g[0]}-{g[1]}.txt", wps, recs)
    write_log(routes, "astar_0-0_1-1.txt", [(0, 0), (1, 1)])  # pair without the other planners: not counted
    raw = read_legacy_network(net)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        t = reproduce_table1(model, routes, include_start=False)
        t_paired = reproduce_table1(model, routes, include_start=False, test="paired")
    assert t["_meta"]["incomplete_pairs"] == [{"start": [0, 0], "goal": [1, 1], "planners": ["astar"]}]
    per = {
        k: [hand_metrics(routes / f"{p}_{s[0]}-{s[1]}_{g[0]}-{g[1]}.txt", raw) for (s, g) in sorted(pairs)]
        for k, p in PLANNER_FILES.items()
    }
    for k in PLANNER_FILES:
        assert t[k]["n"] == 3
        for m in per[k][0]:
            assert t[k][m] == pytest.approx(np.mean([r[m] for r in per[k]]), rel=1e-12)
    for k in ("rrtstar", "astar"):
        for m in ("length_m", "obstacle_pct", "paper_current"):
            # Default: the released analysis' two-sample test; option: paired over the same routes.
            for table, test in ((t, stats.ttest_ind), (t_paired, stats.ttest_rel)):
                p = test([r[m] for r in per[k]], [r[m] for r in per["swp"]]).pvalue
                got = table[k]["p_values"][m]
                if np.isfinite(p):
                    assert got == pytest.approx(min(1.0, 2 * p), rel=1e-9)
                else:
                    assert got is None
