"""The Aldrich Park twin (``--world aldrich``) against the authors' released network and the paper.

Needs the authors' data (``spikenav.formats.authors.data.aldrich_dir()``: ``../shared`` or a fetched copy);
every test that reads it skips with a reason otherwise. The references are independent of the
twin: the network pickle read by :func:`spikenav.formats.authors.legacy.read_legacy_network`, pymap3d for
the GPS positions, and the published Tables I and II.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spikenav.paper import published as paper

REPO = Path(__file__).resolve().parents[2]


def _network() -> Path:
    from spikenav.formats.authors.data import aldrich_dir

    d = aldrich_dir()
    if d is None or not (Path(d) / "fixed_wgts.pkl").is_file():
        pytest.skip("the authors' data is not here (spikenav data fetch, or ../shared): fixed_wgts.pkl missing")
    return Path(d) / "fixed_wgts.pkl"


def _cli(*args, env=None, cwd=None):
    e = dict(os.environ, **(env or {}))
    code = "import sys; from spikenav.cli.main import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=e, cwd=cwd, timeout=900
    )


@pytest.fixture(scope="module")
def spec():
    from spikenav.worlds.aldrich.build import load_twin

    return load_twin(_network())


@pytest.fixture(scope="module")
def trained(tmp_path_factory, spec):
    """A full 350-trial run in the twin (seed 0), as ``spikenav train --world aldrich``."""
    from spikenav.learning.agent import TrainConfig, train

    run = tmp_path_factory.mktemp("twin") / "run"
    # The figures below (and docs/modelling.md "Aldrich twin") were measured with the text rule and
    # the isotropic exploration, the former defaults; the default is now the authors' training rule
    # (driven) and exploration, whose replay of their schedule is tested in tests/learning/.
    train(run, TrainConfig(world="aldrich", trials=350, seed=0, eprop_rule="text", exploration="isotropic"))
    return run


# ---------------------------------------------------------------------- the park from the data
def test_twin_waypoints_at_their_gps_positions_and_the_real_removed_cells(spec):
    import pymap3d

    from spikenav.formats.authors.legacy import read_legacy_network

    raw = read_legacy_network(_network())
    g = spec.graph
    assert g.n_nodes == 243 and g.n_edges == 1720
    lat0, lon0 = raw["latlon"].mean(0)
    e, n, _ = pymap3d.geodetic2enu(raw["latlon"][:, 0], raw["latlon"][:, 1], 0 * raw["latlon"][:, 0], lat0, lon0, 0)
    np.testing.assert_allclose(g.xy, np.column_stack([e, n]), atol=1e-6)
    present = {tuple(rc) for rc in raw["rowcol"].tolist()}
    absent = {(r, c) for r in range(17) for c in range(17)} - present
    assert len(absent) == 46 and set(spec.removed_cells) == absent
    # The removed cells are root surface in the simulator; every waypoint cell is its own surface.
    cells = np.array([spec.frame.to_xy(rc) for rc in sorted(absent)])
    assert np.all(spec.cell_id(cells[:, 0], cells[:, 1]) == g.n_nodes)
    assert np.array_equal(spec.cell_id(g.xy[:, 0], g.xy[:, 1]), np.arange(g.n_nodes))


def test_twin_driven_edges_are_those_that_left_the_initial_delay(spec):
    from spikenav.formats.authors.legacy import read_legacy_network

    raw = read_legacy_network(_network())
    w = raw["weights"]
    untouched = (w[:, 0] == 1.0) & (w[:, 4] == 1.0)
    assert spec.driven.sum() == (~untouched).sum() == 1608


def test_twin_simulated_slope_follows_the_learned_slope_layer(spec):
    """The fitted terrain: the simulator's |pitch|+|roll| per waypoint entered, through the
    twin's calibration, against the authors' learned slope layer (node means, driven edges)."""
    from spikenav.worlds import make_world
    from spikenav.worlds.aldrich.fit import node_means

    world = make_world("aldrich", seed=3, n_pedestrians=0)
    cal = world.spec.calibration()
    sim = np.asarray(cal["slope"].to_cost(world.truth_raw()["slope"]))
    dst, n, d = spec.graph.edge_dst, spec.graph.n_nodes, spec.driven
    a, b = node_means(dst, sim, d, n), node_means(dst, spec.real["slope"], d, n)
    ok = np.isfinite(a) & np.isfinite(b)
    assert np.corrcoef(a[ok], b[ok])[0, 1] >= 0.85
    # and on the same scale: mean cost within 15 % of the authors'
    assert abs(np.mean(a[ok]) - np.mean(b[ok])) <= 0.15 * np.mean(b[ok])


def test_twin_obstacles_where_the_obstacle_and_blocked_layers_are_high(spec):
    from spikenav.worlds.aldrich.fit import node_means

    g = spec.graph
    obs = node_means(g.edge_dst, spec.real["obstacle"], spec.driven, g.n_nodes)
    blk = node_means(g.edge_dst, spec.real["blocked"], spec.driven, g.n_nodes)
    near = np.linalg.norm(g.xy[:, None, :] - spec.trees[None, :, :2], axis=-1).min(1) < 3.0
    assert np.nanmean(obs[near]) > np.nanmean(obs[~near]) + 0.5
    on_bench = np.linalg.norm(g.xy[:, None, :] - spec.benches[None, :, :2], axis=-1).min(1) < 0.1
    assert on_bench.sum() == np.sum(blk >= 1.5) and np.all(blk[on_bench] >= 1.5)


def test_bench_stops_arrivals_but_not_departures(spec):
    """A bench stalls the robot short of its waypoint (never physically there: it arrives only
    by a GPS error, or times out); leaving the waypoint across the bench is free."""
    from spikenav.worlds import make_world

    g = spec.graph
    grid = g.node_at
    rows, cols = grid.shape

    def at(rc):
        r, c = int(rc[0]), int(rc[1])
        return int(grid[r, c]) if 0 <= r < rows and 0 <= c < cols and grid[r, c] >= 0 else None

    benches = [int(np.argmin(np.linalg.norm(g.xy - b[:2], axis=1))) for b in spec.benches]
    w = next(v for v in benches if at(g.rowcol[v] + (0, -1)) is not None and at(g.rowcol[v] + (0, 1)) is not None)
    p, q = at(g.rowcol[w] + (0, -1)), at(g.rowcol[w] + (0, 1))
    outcomes = []
    for seed in range(4):
        world = make_world("aldrich", seed=seed, n_pedestrians=0)
        world.reset(node=p)
        res = world.drive([p, w])
        if res.timed_out:
            outcomes.append("timeout")
        else:
            x, y, _ = world.robot_pose
            assert np.hypot(x - g.xy[w, 0], y - g.xy[w, 1]) >= 1.15  # stopped at the bench, 1.25 m out
            outcomes.append("gps")
            out = world.drive([w, q])  # across the bench
            assert not out.timed_out and out.visits[0].seconds < 30.0
    assert "gps" in outcomes, outcomes  # the departure across the bench was driven at least once


def test_a_waypoints_trees_are_met_on_the_way_in(spec):
    """Obstacle readings go to the waypoint the trees stand at: legs into a tree waypoint read
    more obstacle than legs out of it (which pass its trees), as the authors' map holds them."""
    from spikenav.worlds import make_world

    g = spec.graph
    world = make_world("aldrich", seed=0, n_pedestrians=0, truth_repeats=1)
    obs = world.truth_raw()["obstacle"]
    owners = np.unique(np.argmin(np.linalg.norm(g.xy[None, :, :] - spec.trees[:, None, :2], axis=-1), axis=1))
    into = np.array([obs[g.in_edges[g.in_indptr[i] : g.in_indptr[i + 1]]].mean() for i in owners])
    out = np.array([obs[g.indptr[i] : g.indptr[i + 1]].mean() for i in owners])
    assert len(owners) > 30 and into.mean() > 1.5 * out.mean() and np.mean(into > out) > 0.7, np.mean(into > out)


def test_twin_same_seed_same_run(tmp_path):
    from spikenav.learning.agent import TrainConfig, train

    _network()
    for k in range(2):
        train(
            tmp_path / f"r{k}",
            TrainConfig(world="aldrich", trials=4, seed=5, calibration_drives=4, world_overrides={"truth_repeats": 1}),
        )
    assert (tmp_path / "r0" / "model.npz").read_bytes() == (tmp_path / "r1" / "model.npz").read_bytes()


# ---------------------------------------------------------------------- against the paper
def test_evaluate_readout_legacy_gives_the_papers_table2_on_the_real_map(tmp_path):
    net = _network()
    model = tmp_path / "real.npz"
    assert _cli("import-legacy", str(net), "-o", str(model)).returncode == 0
    p = _cli("evaluate", "--model", str(model), "--readout", "legacy", "--planners", "swp,astar_legacy,naive", "--json")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    for key, pub in (("swp", "swp"), ("astar_legacy", "astar"), ("naive", "naive")):
        assert res[key]["n"] == paper.TABLE2_N_PAIRS
        assert round(res[key]["length_m"], 2) == paper.TABLE2[pub]["length_m"]
        assert round(res[key]["normalized_cost"], 2) == paper.TABLE2[pub]["normalized_cost"]
    # the default (causal) readout differs: the SWP's own least-delay trace-back
    p = _cli("evaluate", "--model", str(model), "--planners", "swp", "--json")
    assert round(json.loads(p.stdout)["swp"]["normalized_cost"], 2) != paper.TABLE2["swp"]["normalized_cost"]


def test_trained_twin_slope_layer_correlates_with_the_real_one(trained):
    from spikenav import import_legacy, load
    from spikenav.paper.twin_check import layer_correlations

    r = layer_correlations(load(trained / "model.npz"), import_legacy(_network()))
    assert r["edges_both"] > 1400
    assert r["slope"]["r"] >= 0.7
    assert r["obstacle"]["r"] >= 0.58 and r["current"]["r"] >= 0.25  # seed 0: 0.66 and 0.40


def test_current_layer_ceiling_for_a_learner_that_moves_every_delay_into_a_waypoint(spec):
    """Why current stays under r = 0.7 with the text's rule: it moves every delay into the
    waypoint entered by the same amount, so a learned map is constant over the edges into a
    node; the best such map (the node means) correlates with the authors' current layer at
    only r ~ 0.67, while slope and obstacle allow r ~ 0.9. (The released rule varies per edge,
    but by the trial schedule: docs/modelling.md, "E-prop: whose eligibility trace".)"""
    from spikenav.worlds.aldrich.fit import node_means

    dst, n, d = spec.graph.edge_dst, spec.graph.n_nodes, spec.driven
    ceiling = {
        k: np.corrcoef(spec.real[k][d], node_means(dst, spec.real[k], d, n)[dst][d])[0, 1]
        for k in ("current", "obstacle", "slope")
    }
    assert ceiling["current"] < 0.7 < ceiling["slope"] and ceiling["obstacle"] > 0.9


def test_trained_twin_table2_beside_the_paper(trained):
    """Lengths within 5 % of the paper's Table II; normalized costs on the same scale (within
    15 %: they follow the map's single largest layer sum, 16-19.1 over seeds against the
    authors' 19.09, see docs/modelling.md) and in the paper's order."""
    from spikenav import load
    from spikenav.paper.twin_check import table2_rows

    rows = table2_rows(load(trained / "model.npz"))
    for key, row in rows.items():
        assert abs(row["length_m"] - row["paper"]["length_m"]) <= 0.05 * row["paper"]["length_m"], key
        assert (
            abs(row["normalized_cost"] - row["paper"]["normalized_cost"]) <= 0.15 * row["paper"]["normalized_cost"]
        ), key
    assert rows["swp"]["normalized_cost"] < rows["astar"]["normalized_cost"] < rows["naive"]["normalized_cost"]


def test_trained_twin_table1_on_the_papers_routes(trained):
    """Table I on the paper's 25 start/goal pairs. The reference for the twin is the authors'
    own map planned on the same pairs (the twin's routes are planned on its final map; the
    paper's were driven on the maps of their day and cost ~11 % more than the final map's SWP
    plans on the same pairs, docs/modelling.md): lengths within 10 % of it and of the paper's
    for A* and the SWP; normalized costs within 15 % of it (they follow the map's single largest
    layer sum, as in Table II above: 16-19.1 over seeds against the authors' 19.09)."""
    from spikenav import import_legacy, load
    from spikenav.formats.authors.legacy import LEGACY_QUERY
    from spikenav.paper.twin_check import paper_routes, table1_rows

    routes = paper_routes(load(trained / "model.npz"))
    rows = table1_rows(trained)
    real = import_legacy(_network())
    for key, planner in (("swp", "swp"), ("astar", "astar_legacy")):
        row = rows[key]
        assert row["n"] == (len(routes) if routes else 25), key
        assert abs(row["length_m"] - row["paper"]["length_m"]) <= 0.10 * row["paper"]["length_m"], key
        if routes:
            opts = {"readout": "legacy"} if planner == "swp" else {}
            ref = [real.plan(s, g, planner=planner, layers=list(LEGACY_QUERY), **opts) for s, g in routes]
            for m, want, tol in (
                ("length_m", np.mean([p.length_m for p in ref]), 0.10),
                ("normalized_cost", np.mean([p.normalized_cost for p in ref]), 0.15),
            ):
                assert abs(row[m] - want) <= tol * want, (key, m, row[m], want)


def test_twin_cli_compares_a_run_with_the_paper(trained):
    p = _cli("twin", str(trained), "--no-table1", "--json")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    rows = {(r["table"], r["key"], r["metric"]): r for r in res["rows"]}
    assert rows[("II", "swp", "length_m")]["paper"] == paper.TABLE2["swp"]["length_m"]
    assert set(res["layers"]) >= {"current", "obstacle", "slope", "edges_both"}


# ---------------------------------------------------------------------- bad input
def test_unknown_world_is_one_line_and_exit_2(tmp_path):
    p = _cli("train", "--world", "atlantis", "--trials", "2", "--out", str(tmp_path / "r"))
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "unknown world 'atlantis'" in p.stderr
    assert "aldrich" in p.stderr and not (tmp_path / "r").exists()


def test_twin_without_the_data_says_how_to_fetch_it(tmp_path):
    env = {
        "SPIKENAV_SHARED": str(tmp_path / "none"),
        "SPIKENAV_DATA": str(tmp_path / "nodata"),
        "XDG_CACHE_HOME": str(tmp_path / "cache"),
    }
    p = _cli("train", "--world", "aldrich", "--trials", "2", "--out", str(tmp_path / "r"), env=env)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "spikenav data fetch" in p.stderr and not (tmp_path / "r").exists()


def test_evaluate_readout_legacy_refused_for_the_exhaustive_mode():
    p = _cli("evaluate", "--grid", "5", "--readout", "legacy")
    assert p.returncode == 2 and "--readout legacy" in p.stderr and p.stderr.count("\n") == 1


def test_report_on_a_twin_run_shows_twin_and_paper_side_by_side(trained, tmp_path):
    """``spikenav report`` on a twin run: the twin-vs-paper tables with the paper's values and
    the twin's own, the layers' r; the simulation's own tables show no paper values."""
    import html as htmllib
    import re

    from spikenav import load
    from spikenav.paper.pipeline import report_run
    from spikenav.paper.twin_check import table2_rows

    res = report_run(trained, tmp_path / "rep", quick=True)
    html = (tmp_path / "rep" / "index.html").read_text()
    text = htmllib.unescape(
        re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", re.sub(r"<(svg|script|style).*?</\1>", "", html, flags=re.S)))
    )
    assert "Table II: the Aldrich twin beside the paper" in text and "Table II from simulation (Aldrich twin)" in text
    assert "The twin's learned layers against the authors'" in text
    want = table2_rows(load(trained / "model.npz"))
    for key, label in (("swp", "SWP (ours)"), ("astar", "A*"), ("naive", "Naive")):
        twin, pap = want[key]["normalized_cost"], paper.TABLE2[key]["normalized_cost"]
        assert f"{label} normalized cost {twin:.2f} {pap:.2f}" in text, label
    # The simulation's own Table II block says the paper's values are not shown there.
    own = text.split("Table II from simulation (Aldrich twin)")[-1].split("Table II: the Aldrich twin")[0]
    assert "not shown" in own and f"{paper.TABLE2['swp']['normalized_cost']:.2f}" not in own
    rows = {(r["table"], r["key"], r["metric"]) for r in res["twin"]["rows"]}
    assert ("II", "swp", "normalized_cost") in rows and res["twin"]["layers"]["edges_both"] > 1400
    assert any(
        p.name.startswith("fig") and "twin-and-paper" in p.name for p in (tmp_path / "rep" / "figures").iterdir()
    )


def test_ideal_readings_on_fresh_schedules_keep_current_under_0_7(spec):
    """Ideal readings learned again with fresh trial schedules: the current layer stays well
    under r = 0.7 with either E-prop rule; the authors' per-edge detail, which per-leg
    readings fit on the schedules they were fitted on, does not carry to fresh ones; obstacle
    and slope reach r >= 0.7 with node-constant readings (docs/modelling.md)."""
    from spikenav import import_legacy
    from spikenav.paper.twin_check import schedule_estimate

    real = import_legacy(_network())
    kw = dict(fit_seeds=range(10, 13), test_seeds=(101, 102))
    text = schedule_estimate(real, "text", "own", **kw)
    released = schedule_estimate(real, "released", "previous", **kw)
    for b in (text, released):
        c = b["current"]
        assert max(c["node_r"], c["free_r"]) < 0.6 and c["fit_r"] > c["free_r"] + 0.1
    assert text["obstacle"]["node_r"] > 0.8 and text["slope"]["node_r"] > 0.7
    assert released["current"]["node_r"] < text["current"]["node_r"]
