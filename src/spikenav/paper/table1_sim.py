"""Table I in simulation: random routes driven in the park by each planner on the learned map.

The paper drove 25 random routes (start and goal at least 3 waypoints apart) with RRT*, A* and
the SWP and measured what the robot experienced. Here every planner plans on the same learned
model and the same combined cost; each route is driven from the same start with the same
world random stream for every planner (common random numbers), so differences come from the
paths, and the comparison against the SWP is a paired t-test (Bonferroni-corrected).

Measured per route: charge drawn (A s) and mean current (A), percentage of control ticks with
an obstacle in view, mean |pitch| + |roll| (degrees), planned length (m), and the path's
normalized cost on the learned map. No learning happens during evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from spikenav.model import Model
from spikenav.paper.stats import ttest_vs
from spikenav.worlds import summarize_visits

METRICS = ("length_m", "normalized_cost", "charge_As", "mean_current_A", "obstacle_pct", "slope_deg")
DEFAULT_PLANNERS = ("swp", "astar", "rrtstar", "naive", "dijkstra", "dstar_lite")


@dataclass
class RouteSpec:
    """One route to drive: start and goal waypoints and the seed of its drive."""

    start: int
    goal: int
    seed: int


def random_routes(model: Model, n: int, rng: np.random.Generator, min_grid_distance: int = 3) -> list[RouteSpec]:
    """``n`` random (start, goal) pairs at Chebyshev distance >= ``min_grid_distance``, reachable."""
    from scipy.sparse.csgraph import connected_components

    g = model.graph
    _, comp = connected_components(g.to_csr_matrix(np.ones(g.n_edges)), directed=True, connection="strong")
    routes: list[RouteSpec] = []
    for _ in range(100_000):
        if len(routes) == n:
            break
        s, t = (int(v) for v in rng.integers(g.n_nodes, size=2))
        if comp[s] != comp[t] or int(g.grid_distance(s, t)) < min_grid_distance:
            continue
        routes.append(RouteSpec(s, t, int(rng.integers(2**31))))
    return routes


def drive_routes(
    world,
    model: Model,
    routes: list[RouteSpec],
    planners=DEFAULT_PLANNERS,
    layers=None,
    planner_options: dict | None = None,
) -> dict:
    """Plan each route with each planner on ``model``, drive it in ``world``, measure.

    Returns
    -------
    dict
        planner key -> ``{"n", metric means..., "p_value", "timeouts", "per_route": {metric: [...]}}``.
        ``p_value`` is the paired two-sided t-test of the route-wise values against the SWP on
        the normalized cost, Bonferroni-corrected; ``p_values`` gives it for every metric.
    """
    from spikenav.planners.base import available

    planner_options = planner_options or {}
    names = [p for p in planners if p in available()]
    per: dict[str, dict[str, Any]] = {p: {m: [] for m in METRICS} | {"timeouts": 0, "paths": []} for p in names}
    for route in routes:
        for name in names:
            opts = dict(planner_options.get(name, {}))
            res = model.planner(name, layers, **opts).plan(route.start, route.goal)
            world.reset(seed=route.seed, node=route.start)
            drive = world.drive(res.nodes)
            summary = summarize_visits(drive.visits)
            row = per[name]
            row["length_m"].append(res.length_m)
            row["normalized_cost"].append(res.normalized_cost)
            for m in ("charge_As", "mean_current_A", "obstacle_pct", "slope_deg"):
                row[m].append(summary[m])
            row["timeouts"] += int(drive.timed_out)
            row["paths"].append(res.path)
    out = {}
    n_comp = max(len(names) - 1, 1)
    for name in names:
        row = per[name]
        entry: dict[str, Any] = {"n": len(routes), "timeouts": row["timeouts"]}
        for m in METRICS:
            entry[m] = float(np.nanmean(row[m])) if row[m] else float("nan")
        entry["p_values"] = {}
        for m in METRICS:
            entry["p_values"][m] = (
                None
                if name == "swp" or "swp" not in per
                else ttest_vs(per["swp"][m], row[m], n_comp, paired=True)["p_value"]
            )
        entry["p_value"] = entry["p_values"]["normalized_cost"]
        entry["per_route"] = {m: [float(v) for v in row[m]] for m in METRICS}
        entry["paths"] = [[list(p) for p in path] for path in row["paths"]]
        out[name] = entry
    return out
