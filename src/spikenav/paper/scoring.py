"""Scoring one planner on many pairs: what :mod:`spikenav.paper.evaluation` builds Table II from.

A planner's paths for all pairs are run as one batch (:func:`run_planner`), scored on the shared
objective (:meth:`~spikenav.planners._common.PathBatch.score`) into one row of means and sds
(:func:`scored_row`), and every row is t-tested against the reference's (:func:`add_pvalues`).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from spikenav.core.layers import CostMap
from spikenav.paper import stats
from spikenav.planners.base import make_planner

if TYPE_CHECKING:
    from spikenav.core.graph import WaypointGraph
    from spikenav.model import Model

#: Layers the paper planned and evaluated with (legacy indices 0, 1, 4, 5).
PAPER_LAYERS = ("current", "obstacle", "slope", "blocked")


def resolve_map(model_or_graph, costmap, layers, delay_resolution):
    """The graph, the cost map to score on and the Model (or None) of an evaluation's input.

    Parameters
    ----------
    model_or_graph : Model or WaypointGraph
    costmap : CostMap or None
        Required with a bare graph; with a Model, None builds it from ``layers`` (default
        :data:`PAPER_LAYERS`, or the model's own layers when it lacks the paper's).
    layers : iterable of str or None
    delay_resolution : int

    Returns
    -------
    (WaypointGraph, CostMap, Model or None)

    Raises
    ------
    ValueError
        A bare graph without its cost map.
    """
    if hasattr(model_or_graph, "layers") and hasattr(model_or_graph, "graph"):
        model = model_or_graph
        graph = model.graph
        if costmap is None:
            if layers is None and not set(PAPER_LAYERS) <= set(model.layers.names):
                layers = model.layers.resolve(None)  # e.g. an imported map's occupancy layer
            costmap = model.costmap(layers if layers is not None else PAPER_LAYERS, delay_resolution)
        return graph, costmap, model
    if costmap is None:
        raise ValueError("give a Model, or a WaypointGraph together with its CostMap")
    return model_or_graph, costmap, None


def _spec(item):
    """Planner spec -> (key, planner name, options)."""
    if isinstance(item, str):
        return item, item, {}
    if len(item) == 2:
        return item[0], item[0], dict(item[1])
    return item[0], item[1], dict(item[2])


def run_specs(planners) -> list[tuple[str, str, dict]]:
    """The ``(key, planner, options)`` that :func:`~spikenav.paper.evaluation.evaluate_pairs` runs, in order: the given ones
    and Dijkstra's optimum if not among them.
    """
    specs = [_spec(p) for p in planners]
    if not any(k == "dijkstra" for k, _, _ in specs):
        specs.append(("dijkstra", "dijkstra", {}))
    return specs


def run_planner(graph, costmap, name: str, starts, goals, **options):
    """Paths of one planner for all pairs (a :class:`~spikenav.planners._common.PathBatch`).

    ``name`` is a registered planner; ``"swp"`` takes ``readout`` and runs as batch waves. A
    planner without ``plan_many`` is run pair by pair (unreachable pairs get an empty path).
    """
    from spikenav.core.errors import NoPathError
    from spikenav.planners._common import PathBatch
    from spikenav.planners._swp_batch import swp_plan_many

    if name == "swp":
        readout = options.pop("readout", "causal")
        options.pop("engine", None)
        return swp_plan_many(graph, costmap, starts, goals, readout=readout)
    planner = make_planner(name, graph, costmap, **options)
    if hasattr(planner, "plan_many"):
        return planner.plan_many(starts, goals)
    paths = []
    for s, g in zip(starts, goals):
        try:
            paths.append(np.asarray(planner.plan(int(s), int(g)).nodes, np.int64))
        except NoPathError:
            paths.append(np.zeros(0, np.int64))
    return PathBatch.from_paths(paths)


def _row(scores, seconds, keep_per_pair, found) -> dict[str, Any]:
    L, C, D = scores["length_m"], scores["normalized_cost"], scores["delay_cost"]
    row: dict[str, Any] = {
        "n": int(np.sum(found)),
        "length_m": float(np.nanmean(L)) if np.any(found) else math.nan,
        "normalized_cost": float(np.nanmean(C)) if np.any(found) else math.nan,
        "delay_cost": float(np.mean(D[found])) if np.any(found) else math.nan,
        "length_m_sd": float(np.nanstd(L, ddof=1)) if np.sum(found) > 1 else math.nan,
        "normalized_cost_sd": float(np.nanstd(C, ddof=1)) if np.sum(found) > 1 else math.nan,
        "unreachable": int(np.sum(~found)),
        "seconds": float(seconds),
    }
    if keep_per_pair:
        row["per_pair"] = {"length_m": L, "normalized_cost": C, "delay_cost": D}
    return row


def evaluate_one(
    graph: WaypointGraph,
    costmap: CostMap,
    model: Model | None,
    name: str,
    opts: dict[str, Any],
    S: npt.NDArray[np.int64],
    G: npt.NDArray[np.int64],
) -> dict[str, Any]:
    """One planner's row of :func:`~spikenav.paper.evaluation.evaluate_pairs`: its paths for all
    pairs ``S`` -> ``G``, scored on ``costmap``.

    ``opts`` may hold ``delay_resolution`` (the planner then searches on ``model``'s map at that
    resolution); the row's ``options`` list what was given.

    Raises
    ------
    ValueError
        A ``delay_resolution`` without a Model.
    """
    t0 = time.perf_counter()
    # A planner may search with finer delays (e.g. the SWP at resolution 10); every path
    # is still scored on the same cost map.
    res = opts.pop("delay_resolution", None)
    if res is not None and model is None:
        raise ValueError("a per-planner delay_resolution needs a Model")
    search = costmap if res is None or model is None else model.costmap(costmap.layers, int(res))
    row = scored_row(graph, search, costmap, name, opts, S, G, t0)
    if res is not None:
        opts["delay_resolution"] = int(res)
    if opts:
        row["options"] = {k: v for k, v in opts.items()}
    return row


def scored_row(
    graph: WaypointGraph,
    search: CostMap,
    costmap: CostMap,
    name: str,
    opts: dict[str, Any],
    S: npt.NDArray[np.int64],
    G: npt.NDArray[np.int64],
    t0: float,
) -> dict[str, Any]:
    """One planner's row: its paths for all pairs ``S`` -> ``G`` searched on ``search``, scored on
    ``costmap``; ``seconds`` counts from ``t0`` (a ``time.perf_counter()``).
    """
    batch = run_planner(graph, search, name, S, G, **opts)
    scores = batch.score(graph, costmap)
    row = _row(scores, time.perf_counter() - t0, True, batch.found)
    row["planner"] = name
    return row


def add_pvalues(rows: dict, reference: str = "swp", metrics=("length_m", "normalized_cost")) -> None:
    """Fill ``p_value``/``p_values``/``ttest`` of every row with ``per_pair`` (in place).

    ``p_values[metric]`` is the Bonferroni-corrected p of the paired test against
    ``rows[reference]``; ``p_value`` is the headline one, on ``normalized_cost`` (None for the
    reference itself).
    """
    keys = [k for k, r in rows.items() if not k.startswith("_") and "per_pair" in r]
    if reference not in rows:
        for k in keys:
            rows[k]["p_value"] = rows[k]["p_values"] = None
        return
    others = [k for k in keys if k != reference]
    ncomp = max(1, len(others))
    ref = rows[reference]["per_pair"]
    rows[reference]["p_value"] = rows[reference]["p_values"] = None
    for k in others:
        tests = {m: stats.ttest_vs(ref[m], rows[k]["per_pair"][m], ncomp, paired=True) for m in metrics}
        rows[k]["p_values"] = {m: tests[m]["p_value"] for m in metrics}
        rows[k]["p_value"] = rows[k]["p_values"].get("normalized_cost")
        rows[k]["ttest"] = {m: {kk: tests[m][kk] for kk in ("t", "p", "n", "n_comparisons")} for m in metrics}
