"""The numbers published in Espino, Bain, Krichmar 2024 (Tables I and II)."""

from __future__ import annotations

from typing import Any

#: Table I (25 real routes). ``current`` is the paper's "current drawn" column, which the
#: released analysis computes as time / mean current (see :mod:`spikenav.paper.table1_authors`).
#: ``significant`` lists the cells marked * (p < 0.05 vs SWP, t-test, Bonferroni).
TABLE1: dict[str, dict[str, Any]] = {  # planner -> column -> mean; "significant" -> columns
    "rrtstar": {
        "length_m": 60.23,
        "paper_current": 468.74,
        "obstacle_pct": 4.45,
        "slope_deg": 7.52,
        "normalized_cost": 24.63,
        "significant": ["length_m", "obstacle_pct"],
    },
    "astar": {
        "length_m": 46.98,
        "paper_current": 382.82,
        "obstacle_pct": 3.95,
        "slope_deg": 7.72,
        "normalized_cost": 21.83,
        "significant": [],
    },
    "swp": {
        "length_m": 46.6,
        "paper_current": 415.89,
        "obstacle_pct": 2.06,
        "slope_deg": 7.57,
        "normalized_cost": 21.67,
        "significant": [],
    },
}
TABLE1_N_ROUTES = 25

#: Table II (all 57086 ordered pairs at grid distance >= 2 on fixed_wgts.pkl).
TABLE2: dict[str, dict[str, Any]] = {
    "rrtstar": {"length_m": 59.01, "normalized_cost": 22.07, "significant": ["length_m", "normalized_cost"]},
    "astar": {"length_m": 51.73, "normalized_cost": 19.55, "significant": ["length_m", "normalized_cost"]},
    "naive": {"length_m": 47.73, "normalized_cost": 21.85, "significant": ["length_m", "normalized_cost"]},
    "swp": {"length_m": 50.91, "normalized_cost": 19.36, "significant": []},
}
TABLE2_N_PAIRS = 57086

#: Display names of planner keys (tables, legends).
LABELS = {
    "swp": "SWP (ours)",
    "astar": "A*",
    "rrtstar": "RRT*",
    "naive": "Naive",
    "dijkstra": "Dijkstra (optimum)",
    "dstar_lite": "D* Lite",
    "astar_admissible": "A* (admissible)",
    "astar_legacy": "A* (released code)",
    "astar_textbook": "A* (correct)",
    "swp_causal": "SWP causal readout",
    "swp_res10": "SWP delay resolution 10",
    "naive_shortest": "shortest route",
    "rrtstar_legacy": "RRT* (released code)",
    "rrtstar_textbook": "RRT* (textbook)",
}
