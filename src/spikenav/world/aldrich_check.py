"""How close the Aldrich twin comes to the paper: learned layers, Table II and Table I.

* :func:`layer_correlations` - Pearson r of each learned layer of a twin run against the
  authors' learned layer, over the edges both runs drove;
* :func:`table2_rows` - Table II on a learned map with the paper's settings (the SWP with the
  released trace-back, the released A*, the paper's Naive) beside the published rows;
* :func:`table1_rows` - Table I in simulation (routes driven in the twin) beside the paper's;
* :func:`twin_tables` - both, as rows ``{planner, metric, twin, paper, source}`` that the
  report can put side by side on the same scale.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import paper
from .aldrich_fit import driven_edges

#: Layers compared with the authors' map (blocked is set by timeouts, not by a reading).
COMPARED = ("current", "obstacle", "slope")
#: Table II with the paper's settings: planner key -> (planner, options) as evaluate runs them.
PAPER_TABLE2 = {"swp": ("swp", {"readout": "legacy"}), "astar": ("astar_legacy", {}), "naive": ("naive", {"legacy": True})}
#: Table I planners: the paper's RRT*, A* and SWP as the released code ran them.
PAPER_TABLE1 = {"rrtstar": ("rrtstar", {}), "astar": ("astar_legacy", {}), "swp": ("swp", {"readout": "legacy"})}


def layer_correlations(model, real_model) -> dict:
    """Pearson r per layer between a twin run's learned map and the authors' one.

    Parameters
    ----------
    model : Model
        Learned in the twin (same graph as ``real_model``: node and edge ids match).
    real_model : Model
        The authors' network (:func:`spikenav.import_legacy`).

    Returns
    -------
    dict
        layer -> ``{"r", "n_edges"}`` over the edges both drove (values off the initial 1),
        plus ``"edges_both"``.
    """
    if model.graph.n_edges != real_model.graph.n_edges or not np.array_equal(model.graph.indices, real_model.graph.indices):
        from .config import WorldError

        raise WorldError("the model was not learned on the Aldrich twin (its graph differs from the authors')")
    mine = {k: np.asarray(model.layers[k]) for k in COMPARED}
    real = {k: np.asarray(real_model.layers[k]) for k in COMPARED}
    both = driven_edges(mine) & driven_edges(real)
    out = {"edges_both": int(both.sum())}
    for k in COMPARED:
        a, b = mine[k][both], real[k][both]
        r = float(np.corrcoef(a, b)[0, 1]) if both.sum() > 2 and a.std() > 0 and b.std() > 0 else float("nan")
        out[k] = {"r": r, "n_edges": int(both.sum())}
    return out


def table2_rows(model, min_grid_distance: int = 2) -> dict:
    """Table II with the paper's settings on ``model``: planner key -> row (with ``paper``)."""
    from ..experiments.table2 import evaluate_pairs

    specs = [(k, name, dict(opts)) for k, (name, opts) in PAPER_TABLE2.items()]
    res = evaluate_pairs(model, planners=specs, min_grid_distance=min_grid_distance, keep_per_pair=False)
    rows = {k: {m: res[k][m] for m in ("n", "length_m", "normalized_cost")} | {"paper": dict(paper.TABLE2[k])}
            for k in PAPER_TABLE2}
    return rows


def paper_routes(model) -> list | None:
    """The paper's 25 Table I start/goal pairs, from the authors' release manifest (None if absent).

    The complete release lists its route logs ``pathanalysis/paths/PLANNER_R-C_R-C.txt`` in
    ``MANIFEST.tsv``; the routes of Table I are those outside ``INCOMPLETE/`` and ``too_short/``.
    """
    from ..data import aldrich_dir

    d = aldrich_dir()
    man = None if d is None else Path(d) / "MANIFEST.tsv"
    if man is None or not man.is_file():
        return None
    pairs = []
    for line in man.read_text().splitlines():
        path = line.split("\t")[0]
        parts = path.split("/")
        if len(parts) != 3 or parts[:2] != ["pathanalysis", "paths"] or not parts[2].startswith("spike_"):
            continue
        try:
            _, a, b = parts[2][:-4].split("_")
            s = tuple(int(v) for v in a.split("-"))
            g = tuple(int(v) for v in b.split("-"))
            pairs.append((model.graph.node(s), model.graph.node(g)))
        except (ValueError, KeyError, Exception):  # noqa: BLE001 - a name we cannot read is skipped
            continue
    return sorted(set(pairs)) or None


def table1_rows(run: str | Path, n_routes: int = 25, routes: str = "paper") -> dict:
    """Table I in simulation on a finished twin run, beside the paper's Table I.

    ``routes="paper"`` drives the paper's own 25 start/goal pairs when the release manifest is
    there (else random ones); ``"random"`` draws ``n_routes`` pairs at grid distance >= 3 from
    the run's seed, as ``spikenav routes`` does.
    """
    from ..agent import TrainConfig, _start_world
    from ..experiments.simroutes import RouteSpec, drive_routes, random_routes
    from ..model import load

    run = Path(run)
    config = TrainConfig(**json.loads((run / "config.json").read_text())["config"])
    model = load(run / "model.npz")
    world, _ = _start_world(config)
    rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(3)[2])
    pairs = paper_routes(model) if routes == "paper" else None
    if pairs:
        specs = [RouteSpec(s, g, int(rng.integers(2**31))) for s, g in pairs]
    else:
        specs = random_routes(model, n_routes, rng)
    planners = list(PAPER_TABLE1)
    opts = {k: o for k, (_, o) in PAPER_TABLE1.items() if o}
    res = _drive(world, model, specs, planners, opts)
    return {k: {m: res[k][m] for m in ("n", "length_m", "normalized_cost", "obstacle_pct", "slope_deg", "timeouts")}
            | {"paper": dict(paper.TABLE1[k])} for k in planners}


def _drive(world, model, specs, planners, opts):
    from ..experiments.simroutes import drive_routes

    # astar (paper) is the released A*; drive_routes plans with registered names as keys.
    named = {"astar": "astar_legacy"}
    out = {}
    for key in planners:
        name = named.get(key, key)
        r = drive_routes(world, model, specs, planners=(name,), planner_options={name: opts.get(key, {})})
        out[key] = r[name]
    return out


def twin_tables(run: str | Path) -> list[dict]:
    """Twin and paper side by side: ``{table, planner, metric, twin, paper, source}`` rows.

    ``source`` says where each twin number comes from (the run, the settings); the paper's
    numbers come from :mod:`spikenav.paper`.
    """
    from ..model import load

    run = Path(run)
    rows = []
    t2 = table2_rows(load(run / "model.npz"))
    for k, row in t2.items():
        for m in ("length_m", "normalized_cost"):
            rows.append({"table": "II", "planner": paper.LABELS.get(k, k), "metric": m, "twin": row[m],
                         "paper": row["paper"][m], "source": f"{run}/model.npz, all pairs at grid distance >= 2, "
                         f"{PAPER_TABLE2[k][0]} {PAPER_TABLE2[k][1] or ''}".strip()})
    t1 = table1_rows(run)
    for k, row in t1.items():
        for m in ("length_m", "normalized_cost"):
            rows.append({"table": "I", "planner": paper.LABELS.get(k, k), "metric": m, "twin": row[m],
                         "paper": row["paper"][m], "source": f"{run}: {row['n']} routes driven in the twin"})
    return rows
