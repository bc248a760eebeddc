"""The map import bench case runs, verifies its import and reports both ratios (no timing asserted)."""

from spikenav.bench import cases
from spikenav.bench.cases_import import case_map_import
from spikenav.bench.runner import CASES


def test_map_import_case_verifies_and_reports_time_and_memory():
    assert CASES["map import"] is case_map_import
    r = case_map_import(cases.Context(quick=True, out_dir=None, out_stem="bench", seed=0, user_map=None))
    assert r["verified"] is True
    assert r["ratio"] > 0 and r["memory_ratio"] > 0 and r["png_ratio"] > 0
    assert any("verified" in n for n in r["notes"])
