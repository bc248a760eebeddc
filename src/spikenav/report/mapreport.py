"""The report of a map: ``spikenav report MAP.yaml|M.npz -o DIR`` on a Nav2 map, a route graph
or any model file (no training run needed).

Sections: the map (its image in the map frame, or its graph), the planners on it (Table II's
measures on the map's pairs: every pair on small maps, a seeded sample on large ones, paired
t-tests against the SWP), and example routes drawn on the map image (the SWP beside Dijkstra's
optimum and the shortest route). ``DIR/results.json`` holds the numbers.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from spikenav.paper.evaluation import NamedSpec

#: Planners compared on a map: (row key, registered planner, options).
MAP_PLANNERS: tuple[NamedSpec, ...] = (
    ("swp", "swp", {}),
    ("dijkstra", "dijkstra", {}),
    ("astar_admissible", "astar_admissible", {}),
    ("naive", "naive", {}),
)
#: Maps up to this many waypoints are evaluated on every pair (at most ~90,000 pairs).
ALL_PAIRS_MAX_NODES = 300
#: Pairs sampled on larger maps (``quick``: fewer).
SAMPLED_PAIRS, QUICK_PAIRS = 200, 40
#: Example routes drawn on the map.
N_ROUTES = 3
ROUTE_COLOURS = {"swp": "#e4007c", "dijkstra": "#1f77b4", "naive": "#ff7f0e"}


def _pairs(model, quick: bool, seed: int):
    from spikenav.paper.evaluation import all_pairs, sample_pairs

    g = model.graph
    if g.n_nodes <= ALL_PAIRS_MAX_NODES:
        return all_pairs(g, 2), "every ordered pair not joined by one step"
    n = QUICK_PAIRS if quick else SAMPLED_PAIRS
    return sample_pairs(g, n, 2, seed), f"{n} ordered pairs drawn with seed {seed} (not joined by one step)"


def _example_routes(pairs, swp_row: dict, k: int = N_ROUTES):
    """The ``k`` pairs whose SWP route is longest in metres (they cross the map), from the
    evaluation's own per-pair lengths (NaN: unreachable).
    """
    length = np.asarray(swp_row["per_pair"]["length_m"], float)
    order = [i for i in np.argsort(-np.nan_to_num(length, nan=-1.0), kind="stable") if np.isfinite(length[i])][:k]
    return [(int(pairs[0][i]), int(pairs[1][i])) for i in order]


def route_figure(model, start: int, goal: int):
    """The SWP, Dijkstra and the shortest route from ``start`` to ``goal`` on the map (image)."""
    from spikenav.report.mapfigure import routes_figure

    keys = ("swp", "dijkstra", "naive")
    return routes_figure(model, [model.plan(start, goal, planner=k) for k in keys], [ROUTE_COLOURS[k] for k in keys])


def _planner_table(report, res: dict, path, pairs_note: str) -> None:
    from spikenav.report.sections import bonferroni_note, cost_pvalue, planner_label, planner_rows

    rows = planner_rows(res)
    n = max((r.get("n", 0) or 0 for r in rows.values()), default=0)
    report.add_meta(
        {
            "Source": f"{path}: the map's own costs (no paper values: the paper's are on its park's scale)",
            "n": f"{n} pairs: {pairs_note}",
            "Statistics": "means over pairs; p: " + bonferroni_note(res).format("pairs"),
        }
    )
    out = []
    for k, r in rows.items():
        out.append(
            {
                "planner": planner_label(k, r),
                "pairs": r.get("n"),
                "unreachable": r.get("unreachable"),
                "length (m)": r.get("length_m"),
                "normalized cost": r.get("normalized_cost"),
                "p (cost vs SWP)": cost_pvalue(r),
            }
        )
    report.add_table(
        f"The planners on {n} pairs of this map: means",
        out,
        note="Length: metres along the route. Normalized cost: the sum of the rescaled (1-10) costs of "
        "the edges driven, as in the paper's Table II. Dijkstra: the least-cost route; A* "
        "(admissible): the same cost, found with a heuristic; Naive: the shortest route in metres.",
    )


def build_map_report(path, out, quick: bool = False, seed: int = 0, log=lambda s: None, bar: bool = False) -> dict:
    """Evaluate the planners on the map at ``path`` and write ``out/index.html`` and ``out/results.json``."""
    from spikenav._util import jsonio
    from spikenav._util.atomic import write_text_atomic
    from spikenav.paper.evaluation import evaluate_pairs
    from spikenav.report.html import Report
    from spikenav.report.mapfigure import show_figure
    from spikenav.report.mapimage import imported_kind

    t0 = time.perf_counter()
    from spikenav.model import load_map

    model = load_map(path)
    g = model.graph
    kind = imported_kind(model) or "model"
    log(f"{path}: {kind}, {g.n_nodes} waypoints; pairs")
    pairs, pairs_note = _pairs(model, quick, seed)
    specs = [(k, name, dict(opts)) for k, name, opts in MAP_PLANNERS]
    log(f"{len(pairs[0])} pairs x {len(specs)} planners")
    from spikenav._util.progress import progress_bar

    with progress_bar("planners on the map's pairs", len(specs), enabled=bar) as update:
        res = evaluate_pairs(model, planners=specs, pairs=pairs, progress=lambda key: update(status=key))
    examples = _example_routes(pairs, res["swp"])
    for row in res.values():
        row.pop("per_pair", None)
    settings = {
        "source": str(path),
        "kind": kind,
        "waypoints": g.n_nodes,
        "edges": g.n_edges,
        "layers": list(model.costmap(None).layers),
        "pairs": pairs_note,
        "seed": seed,
    }
    meta = model.meta.get("map") if isinstance(model.meta, dict) else None
    if isinstance(meta, dict):
        settings.update(
            resolution_m=meta.get("resolution"),
            origin=meta.get("origin"),
            downsample=meta.get("downsample", 1),
            image=meta.get("image"),
        )
    report = Report(f"spikenav report: {Path(path).name}", settings=settings)
    report.add_section("The map")
    report.add_figure(
        "The map as planned on: "
        + (
            "its image in the map frame, each cell grey by its cost of entry "
            "(white: cost 1), black where there is no waypoint."
            if kind == "map"
            else "waypoints and edges, each half segment coloured by the cost of driving into the waypoint it "
            "touches" + (", node labels the graph's own ids." if kind == "route graph" else ".")
        ),
        show_figure(model),
    )
    report.add_section("Planners on this map")
    _planner_table(report, res, path, pairs_note)
    report.add_section("Routes on the map")
    for a, b in examples:
        report.add_figure(
            "The SWP's route (magenta), Dijkstra's least-cost route (blue) and the shortest route "
            "(orange) between the same waypoints; start: white circle, goal: gold star.",
            route_figure(model, a, b),
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    page = report.write(out / "index.html")
    results = {
        "settings": settings,
        "planners": {
            k: {m: v for m, v in r.items() if not m.startswith("_")} for k, r in res.items() if not k.startswith("_")
        },
        "routes": [[int(a), int(b)] for a, b in examples],
        "seconds": time.perf_counter() - t0,
        "report": str(page),
    }
    write_text_atomic(out / "results.json", jsonio.dumps(results, indent=1))
    return results
