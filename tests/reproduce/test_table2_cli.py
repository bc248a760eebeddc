"""Table II on fixed_wgts.pkl, and the reproduce CLI's errors, help and JSON shapes."""

from __future__ import annotations

import json

import pytest
from repro_helpers import shared, write_log, write_network_pickle

from spikenav.cli.main import main
from spikenav.model import import_legacy
from spikenav.paper import table2_authors as t2


@pytest.fixture(scope="module")
def aldrich():
    return import_legacy(shared("fixed_wgts.pkl"))


def test_table2_module_rows(aldrich):
    res = t2.run_table2(aldrich, readout="legacy", rrt_seeds=1)
    assert res["swp"]["n"] == 57086
    assert round(res["swp"]["length_m"], 2) == 50.91 and round(res["swp"]["normalized_cost"], 2) == 19.36
    assert round(res["astar"]["normalized_cost"], 2) == 19.55 and round(res["astar"]["length_m"], 2) == 51.73
    assert round(res["naive"]["normalized_cost"], 2) == 21.85 and round(res["naive"]["length_m"], 2) == 47.73
    # the paper's RRT* row is the released RRT*: within 0.5 m and 0.15 of 59.01 / 22.07
    assert res["rrtstar"]["planner"] == "rrtstar_legacy" and res["rrtstar"]["n"] == 57086
    assert abs(res["rrtstar"]["length_m"] - 59.01) < 0.5 and abs(res["rrtstar"]["normalized_cost"] - 22.07) < 0.15
    # the textbook RRT* is a different algorithm and gives different figures
    assert res["rrtstar_textbook"]["planner"] == "rrtstar"
    assert abs(res["rrtstar_textbook"]["length_m"] - res["rrtstar"]["length_m"]) > 1.0
    curves = t2.fig6_curves(res)
    assert {"swp", "astar", "naive"} <= set(curves)


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "table1", "--network", "/nonexistent/net.pkl", "--routes", "/nonexistent"],
        ["reproduce", "table2", "--network", "/nonexistent/net.pkl"],
        ["reproduce", "learning", "--checkpoints", "/nonexistent/ckpt"],
        ["reproduce", "adaptation", "--before", "/nonexistent/a.pkl", "--after", "/nonexistent/b.pkl"],
    ],
)
def test_missing_file_exits_2_with_one_line(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err and "Traceback" not in err


def test_missing_routes_folder(tmp_path, capsys):
    net = write_network_pickle(tmp_path / "net.pkl", 3, 3)
    assert main(["reproduce", "table1", "--network", str(net), "--routes", str(tmp_path / "nope")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


@pytest.mark.parametrize("sub", ["table1", "table2", "learning", "adaptation"])
def test_help(sub, capsys):
    with pytest.raises(SystemExit) as e:
        main(["reproduce", sub, "--help"])
    assert e.value.code == 0
    assert "--json" in capsys.readouterr().out


def test_table1_cli_json_shape_and_warning(tmp_path, capsys):
    net = write_network_pickle(tmp_path / "net.pkl", 3, 3)
    routes = tmp_path / "routes"
    routes.mkdir()
    for p in ("RRT", "astar", "spike"):
        write_log(routes, f"{p}_0-0_2-2.txt", [(0, 0), (1, 1), (2, 2)])
    (routes / "spike_0-0_1-1.txt").write_text("[(0, 0), (1, 1)]\n[[0.0, 0, 0.0, 0, 0, 0.0, 0], [1.0, 2\n")
    assert main(["reproduce", "table1", "--network", str(net), "--routes", str(routes), "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert set(out) == {"rrtstar", "astar", "swp", "_meta"}
    for k in ("rrtstar", "astar", "swp"):
        assert {
            "n",
            "length_m",
            "normalized_cost",
            "p_value",
            "paper_current",
            "mean_current_A",
            "charge_As",
            "obstacle_pct",
            "slope_deg",
        } <= set(out[k])
    assert out["swp"]["p_value"] is None
    assert out["_meta"]["skipped"][0]["file"] == "spike_0-0_1-1.txt"
    assert "spike_0-0_1-1.txt" in cap.err and cap.err.count("\n") == 1


def test_table1_cli_on_released_data(capsys):
    net, routes = shared("fixed_wgts.pkl"), shared("routes")
    assert main(["reproduce", "table1", "--network", str(net), "--routes", str(routes)]) == 0
    cap = capsys.readouterr()
    assert "ignored 2 subfolder(s)" in cap.err and "INCOMPLETE/" in cap.err
    assert "Table I: 25 routes" in cap.out and "SWP (authors')" in cap.out and "SWP (ours)" not in cap.out
    assert "Path length" in cap.out and "46.60" in cap.out and "415.89" in cap.out
    assert "significant vs SWP, RRT*: length_m, obstacle_pct (paper: length_m, obstacle_pct)" in cap.out
    assert "significant vs SWP, A*: none (paper: none)" in cap.out
    assert "with start record dropped:" in cap.out and "376.74 (not 415.89)" in cap.out
