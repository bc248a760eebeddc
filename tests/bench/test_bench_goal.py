"""The goal-directed bench cases (quick sizes): every peer side by side, our route cost = scipy's."""

import numpy as np

from spikenav.bench.cases_goal import WAREHOUSE_SHAPE, warehouse_cells
from spikenav.bench.runner import run_suite, select


def test_goal_cases_verify_against_scipy_and_name_the_peers():
    report = run_suite(select("goal-uniform,goal-varied,goal-warehouse"), quick=True)
    for case in report["cases"]:
        assert case.get("verified") is True, case["notes"]
        assert {"scipy dijkstra", "pyastar2d", "skimage MCP_Geometric", "tcod pathfinder"} <= set(case["peers"])
        assert case["ratio"] is not None and case["ratio"] > 0


def test_warehouse_map_has_nav2s_size_and_free_cells():
    occ, keep, cost = warehouse_cells()
    assert occ.shape == WAREHOUSE_SHAPE
    assert abs(int((~occ).sum()) - 1_422_292) < 0.01 * 1_422_292  # Nav2's warehouse map: 1,422,292 free cells
    assert not np.any(keep & occ) and cost[keep].min() == 1.0
