"""The suite itself: JSON schema of ``spikenav bench --quick --json``, and runs without peers."""

from __future__ import annotations

import json
import sys

from spikenav.bench import peers
from spikenav.bench.runner import CASES, run_suite, select
from spikenav.cli.main import main

REQUIRED = {"name", "ours_s", "peers", "ratio", "target", "met"}


def test_quick_json_schema(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "--quick", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) >= {"machine", "cases"}
    m = report["machine"]
    assert {"numpy", "numba", "numba_threading_layer", "numpy_config"} <= set(m)
    # every case but the one on the user's own map, which needs --model
    assert [c["name"] for c in report["cases"]] == [n for n in CASES if n != "your map"]
    for c in report["cases"]:
        assert REQUIRED <= set(c), c["name"]
        assert isinstance(c["peers"], dict)
        assert c["met"] in (True, False, None)
        if not c.get("skipped"):
            assert c.get("verified", True), c["name"]


def test_out_file_and_figure(tmp_path):
    out = tmp_path / "b.json"
    assert main(["bench", "--quick", "--cases", "scaling,park-query", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert [c["name"] for c in report["cases"]] == ["scaling", "park query"]
    assert (tmp_path / "b_scaling.png").stat().st_size > 0


def test_unknown_case_is_a_usage_error(capsys):
    assert main(["bench", "--cases", "nope"]) == 2
    assert "unknown case" in capsys.readouterr().err


def test_runs_without_optional_peers(monkeypatch):
    # the peers' imports fail as if they were not installed
    monkeypatch.setitem(sys.modules, "pyastar2d", None)
    monkeypatch.setitem(sys.modules, "skimage", None)
    monkeypatch.setitem(sys.modules, "skimage.graph", None)
    assert peers.load("pyastar2d") is None and peers.load("skimage") is None
    report = run_suite(select("big-query,memory,big-wave"), quick=True)
    assert set(report["skipped_peers"]) == {"pyastar2d", "scikit-image"}
    bq = report["cases"][0]
    assert bq["peers"] == {} and bq["verified"] and bq["ours_s"] > 0
    assert any("pyastar2d not installed" in n for n in bq["notes"])
    assert report["cases"][1]["peers"] == {}
    assert "scipy dijkstra" in report["cases"][2]["peers"]


def test_park_cases_without_shared(monkeypatch, tmp_path):
    monkeypatch.setenv("SPIKENAV_SHARED", str(tmp_path / "absent"))
    monkeypatch.setenv("SPIKENAV_DATA", str(tmp_path / "absent-fetched"))
    report = run_suite(select("park-query,park-reference"), quick=True)
    for c in report["cases"]:
        assert any("generated 17x17 map" in n for n in c["notes"])
        assert c["verified"]


def test_park_query_names_what_each_side_computes():
    report = run_suite(select("park-query"), quick=True)
    c = report["cases"][0]
    assert c["verified"] and c["inner_s"] > 0 and c["ratio_inner"] > 0
    assert set(c["computes"]) >= {
        "Model.plan",
        "PathQuery",
        "scipy dijkstra",
        "igraph",
        "networkx astar",
        "networkx bidirectional",
    }
    assert "point to point" in c["computes"]["igraph"] and "single-source" in c["computes"]["scipy dijkstra"]
    assert not any("not run" in n for case in report["cases"] for n in case["notes"])
