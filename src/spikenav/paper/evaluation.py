"""Table II: every planner on all ordered (start, goal) pairs of a map.

The paper simulated "all possible paths" on the learned map: the 57086 ordered pairs of
``fixed_wgts.pkl`` whose Chebyshev grid distance is at least 2, planning with layers current,
obstacle, slope and blocked. Each path is scored on the shared objective: ``length_m`` = sum of
haversine edge lengths, ``normalized_cost`` = sum of the rescaled float values of its edges
(always on the trained map, whatever map the planner searched).

Every planner runs as one batch (``plan_many``; the SWP as a batch of full waves), so a full
table takes seconds. Statistics: paired two-sided t-tests of each planner against the SWP on
the same pairs, Bonferroni-corrected by the number of planners compared (see
:mod:`spikenav.paper.stats`).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from spikenav.core.layers import CostMap, to_delays
from spikenav.paper import published as paper
from spikenav.paper.pairs import MAX_ALL_PAIRS_NODES, all_pairs, pair_distance, sample_pairs  # noqa: F401  (here too)
from spikenav.paper.scoring import (  # noqa: F401  (the evaluation's parts, importable from here as before)
    PAPER_LAYERS,
    add_pvalues,
    evaluate_one,
    resolve_map,
    run_planner,
    run_specs,
    scored_row,
)

if TYPE_CHECKING:
    from spikenav.core.graph import WaypointGraph

#: A planner to evaluate in full: ``(key, planner name, options)``.
NamedSpec = tuple[str, str, dict[str, Any]]
#: A planner to evaluate: its key, ``(key, options)`` or ``(key, planner name, options)``.
PlannerSpec = str | tuple[str, dict[str, Any]] | NamedSpec

PAPER_N_PAIRS = paper.TABLE2_N_PAIRS
DEFAULT_PLANNERS = (
    "swp",
    "astar",
    "astar_admissible",
    "astar_legacy",
    "rrtstar",
    "rrtstar_legacy",
    "naive",
    "dijkstra",
    "dstar_lite",
)


def uniform_costmap(costmap: CostMap) -> CostMap:
    """The untrained map: every value 1 (an all-constant map rescales to 1), every delay equal."""
    v = np.ones_like(np.asarray(costmap.values, np.float64))
    return CostMap(v, to_delays(v, costmap.delay_resolution), costmap.layers, costmap.delay_resolution)


def evaluate_pairs(
    model_or_graph,
    costmap: CostMap | None = None,
    planners: Sequence = DEFAULT_PLANNERS,
    min_grid_distance: int = 2,
    layers: Iterable[str] | None = None,
    delay_resolution: int = 1,
    reference: str = "swp",
    pairs: tuple[np.ndarray, np.ndarray] | None = None,
    keep_per_pair: bool = True,
    options: dict | None = None,
    progress=None,
) -> dict:
    """Run planners on all pairs and compare them with the reference (the SWP).

    Parameters
    ----------
    model_or_graph : Model or WaypointGraph
        With a Model the cost map is ``model.costmap(layers or PAPER_LAYERS, delay_resolution)``.
    costmap : CostMap, optional
        Required with a bare graph; it is also the map every path is scored on.
    planners : sequence
        Planner keys (registered names, e.g. ``"swp"``, ``"astar"``), or ``(key, options)`` /
        ``(key, planner_name, options)`` tuples, e.g. ``("swp_causal", "swp", {"readout": "causal"})``
        or ``("naive_paper", "naive", {"legacy": True})``; the option ``delay_resolution`` makes a
        planner search on finer delays (scored on the same map). ``dijkstra`` (the optimum) is
        always added.
    min_grid_distance : int
        Keep ordered pairs whose Chebyshev distance is at least this (paper: 2 -> 57086 pairs).
    reference : str
        Key every other planner is t-tested against.
    pairs : (starts, goals), optional
        Explicit pairs instead of all pairs.
    keep_per_pair : bool
        Keep the per-pair arrays (``row["per_pair"]``) for statistics and figures.
    options : dict, optional
        Extra options per key, merged into the spec's options.
    progress : callable, optional
        Called with each planner's key after it has run (e.g. to advance a progress bar).

    Returns
    -------
    dict
        key -> ``{n, length_m, normalized_cost, delay_cost, ..._sd, unreachable, seconds,
        p_value: {length_m, normalized_cost} (None for the reference), ttest: {...}, per_pair}``,
        plus ``"_meta"`` with the pair count and settings.

    Raises
    ------
    ValueError
        A bare graph without its cost map, or a per-planner ``delay_resolution`` without a Model.

    Examples
    --------
    >>> from spikenav import CostLayers, Model, WaypointGraph
    >>> g = WaypointGraph.grid(4, 4, 5.0)
    >>> model = Model(g, CostLayers(g.n_edges, ["current", "obstacle", "slope", "blocked"]))
    >>> from spikenav.paper import evaluate_pairs
    >>> res = evaluate_pairs(model, planners=["swp", "astar"], keep_per_pair=False)
    >>> [k for k in res], res["_meta"]["n_pairs"], res["swp"]["normalized_cost"] >= res["dijkstra"]["normalized_cost"]
    (['swp', 'astar', 'dijkstra', '_meta'], 156, True)
    """
    graph, costmap, model = resolve_map(model_or_graph, costmap, layers, delay_resolution)
    S, G = (np.asarray(a, np.int64) for a in (pairs if pairs is not None else all_pairs(graph, min_grid_distance)))
    out: dict[str, Any] = {}
    for key, name, opts in run_specs(planners):
        out[key] = evaluate_one(graph, costmap, model, name, {**opts, **(options or {}).get(key, {})}, S, G)
        if progress is not None:
            progress(key)
    add_pvalues(out, reference)
    if not keep_per_pair:
        drop_per_pair(out)
    out["_meta"] = _pairs_meta(len(S), min_grid_distance, costmap, reference)
    return out


def drop_per_pair(rows: dict[str, Any]) -> None:
    """Remove every row's per-pair arrays (in place), once the statistics are computed."""
    for row in rows.values():
        row.pop("per_pair", None)


def _pairs_meta(n_pairs: int, min_grid_distance: int, costmap: CostMap, reference: str) -> dict[str, Any]:
    """The ``"_meta"`` of :func:`evaluate_pairs`: what was evaluated, and how it was tested."""
    return {
        "n_pairs": int(n_pairs),
        "min_grid_distance": int(min_grid_distance),
        "layers": list(costmap.layers),
        "delay_resolution": int(costmap.delay_resolution),
        "reference": reference,
        "test": "paired two-sided t-test (scipy.stats.ttest_rel), Bonferroni over the compared planners",
    }


def reproduce_table2(
    model,
    readout: str = "legacy",
    delay_resolution: int = 1,
    rrt_seeds: int = 3,
    layers: Iterable[str] | None = None,
    min_grid_distance: int = 2,
    keep_per_pair: bool = False,
) -> dict:
    """The paper's Table II settings plus the corrected planners, as a JSON-serialisable dict.

    Rows (keys) follow the paper's columns: ``swp`` (readout ``readout``, delays at
    ``delay_resolution``), ``astar`` (the paper's "A*": planner ``astar_legacy``, the released
    A* on the trained map), ``naive`` (the paper's "Naive": the
    released A* on the untrained map, all delays equal, scored on the trained map),
    ``rrtstar`` (the paper's "RRT*": planner ``rrtstar_legacy``, the released RRT*; mean and
    sd over ``rrt_seeds`` seeds, each seed's figures and time in ``per_seed``), and for
    comparison ``rrtstar_textbook`` (planner ``rrtstar``, seed 0), ``swp_causal``,
    ``swp_res10`` (delay resolution 10, causal readout), ``astar_textbook`` (planner ``astar``,
    the correctly implemented A* with the same Euclidean heuristic),
    ``astar_admissible``, ``dstar_lite``, ``naive_shortest`` (true shortest route) and
    ``dijkstra`` (the optimum). Rows the paper published carry ``paper``; p-values are paired
    t-tests against ``swp``, Bonferroni-corrected over all compared rows (RRT*: seed 0's paths).

    Parameters
    ----------
    model : Model
        The learned map (the paper's: ``import_legacy("fixed_wgts.pkl")``).
    readout : ``"legacy"`` (the released trace-back) or ``"causal"``
    delay_resolution : int
        The SWP's delays are ``round(K * cost)``.
    rrt_seeds : int
        Seeds of the released RRT* (its row is the mean over them).
    layers : iterable of str, optional
        Default: the paper's (current, obstacle, slope, blocked).
    min_grid_distance : int
    keep_per_pair : bool
        Keep each row's per-pair arrays (for Fig. 6).

    Returns
    -------
    dict
        Planner key -> row (as :func:`evaluate_pairs`), plus ``"_meta"``.

    Examples
    --------
    >>> from spikenav import CostLayers, Model, WaypointGraph
    >>> from spikenav.paper import reproduce_table2
    >>> grid = WaypointGraph.grid(4, 4, 5.0)
    >>> res = reproduce_table2(Model(grid, CostLayers(grid.n_edges, ["current", "obstacle", "slope", "blocked"])),
    ...                        rrt_seeds=1)
    >>> res["swp"]["n"], "paper" in res["swp"], "paper" in res["dijkstra"]
    (156, True, False)
    """
    graph, costmap, _ = resolve_map(model, None, layers if layers is not None else PAPER_LAYERS, delay_resolution)
    S, G = all_pairs(graph, min_grid_distance)
    rows = _table2_rows(graph, costmap, model.costmap(costmap.layers, 10), S, G, readout, rrt_seeds)
    add_pvalues(rows, "swp")
    for key, pub in paper.TABLE2.items():
        if key in rows:
            rows[key]["paper"] = dict(pub)
    if not keep_per_pair:
        drop_per_pair(rows)
    rows["_meta"] = {
        "n_pairs": int(len(S)),
        "paper_n_pairs": PAPER_N_PAIRS,
        "min_grid_distance": int(min_grid_distance),
        "layers": list(costmap.layers),
        "delay_resolution": int(delay_resolution),
        "readout": readout,
        "rrt_seeds": int(rrt_seeds),
        "test": "paired two-sided t-test vs swp (scipy.stats.ttest_rel), Bonferroni over the compared rows",
    }
    return rows


def _table2_rows(
    graph: WaypointGraph,
    costmap: CostMap,
    cm10: CostMap,
    S: npt.NDArray[np.int64],
    G: npt.NDArray[np.int64],
    readout: str,
    rrt_seeds: int,
) -> dict[str, Any]:
    """Every row of :func:`reproduce_table2`, each planner's paths scored on the trained map."""
    rows: dict[str, Any] = {}

    def run(key: str, name: str, cm_search: CostMap, **opts: Any) -> None:
        rows[key] = scored_row(graph, cm_search, costmap, name, opts, S, G, time.perf_counter())
        if opts:
            rows[key]["options"] = dict(opts)

    run("swp", "swp", costmap, readout=readout)
    run("astar", "astar_legacy", costmap)
    run("naive", "astar_legacy", uniform_costmap(costmap))
    rows["naive"]["options"] = {"untrained_map": True}
    seeds = []
    t0 = time.perf_counter()
    for seed in range(int(rrt_seeds)):
        run(f"_rrt{seed}", "rrtstar_legacy", costmap, seed=seed)
        seeds.append(rows.pop(f"_rrt{seed}"))
    if seeds:
        rr = dict(seeds[0])
        Ls = [s["length_m"] for s in seeds]
        Cs = [s["normalized_cost"] for s in seeds]
        rr.update(
            {
                "length_m": float(np.mean(Ls)),
                "normalized_cost": float(np.mean(Cs)),
                "length_m_seed_sd": float(np.std(Ls, ddof=1)) if len(Ls) > 1 else 0.0,
                "normalized_cost_seed_sd": float(np.std(Cs, ddof=1)) if len(Cs) > 1 else 0.0,
                "seeds": list(range(int(rrt_seeds))),
                "per_seed": {"length_m": Ls, "normalized_cost": Cs, "seconds": [s["seconds"] for s in seeds]},
                "seconds": float(time.perf_counter() - t0),
                "seconds_per_seed": float((time.perf_counter() - t0) / len(seeds)),
            }
        )
        rows["rrtstar"] = rr
    run("rrtstar_textbook", "rrtstar", costmap, seed=0)
    run("swp_causal", "swp", costmap, readout="causal")
    run("swp_res10", "swp", cm10, readout="causal")
    run("astar_textbook", "astar", costmap)
    run("astar_admissible", "astar_admissible", costmap)
    run("dstar_lite", "dstar_lite", costmap)
    run("naive_shortest", "naive", costmap)
    run("dijkstra", "dijkstra", costmap)
    return rows
