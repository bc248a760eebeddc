"""How close the Aldrich twin comes to the paper: learned layers, Table II and Table I.

* :func:`layer_correlations` - Pearson r of each learned layer of a twin run against the
  authors' learned layer, over the edges both runs drove;
* :func:`table2_rows` - Table II on a learned map with the paper's settings (the SWP with the
  released trace-back, the released A*, the paper's Naive) beside the published rows;
* :func:`table1_rows` - Table I in simulation (routes driven in the twin) beside the paper's;
* :func:`compare_run` / :func:`twin_tables` - all of it for a run, as rows ``{table, planner,
  metric, twin, paper, diff_pct, source}`` that the report can put side by side on one scale.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import paper
from ..errors import SpikenavError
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
    if d is None:
        return None
    names = []
    man = Path(d) / "MANIFEST.tsv"
    if man.is_file():  # the shared copy: the release's file list
        names = [ln.split("\t")[0] for ln in man.read_text().splitlines()]
    elif (Path(d) / "pathanalysis" / "paths").is_dir():  # a fetched release
        names = [f"pathanalysis/paths/{p.name}" for p in sorted((Path(d) / "pathanalysis" / "paths").glob("*.txt"))]
    pairs = []
    for path in names:
        parts = path.split("/")
        if len(parts) != 3 or parts[:2] != ["pathanalysis", "paths"] or not parts[2].startswith("spike_"):
            continue
        try:
            _, a, b = parts[2][:-4].split("_")
            s = tuple(int(v) for v in a.split("-"))
            g = tuple(int(v) for v in b.split("-"))
            pairs.append((model.graph.node(s), model.graph.node(g)))
        except (ValueError, SpikenavError):  # a name we cannot read, or a removed cell: skipped
            continue
    return sorted(set(pairs)) or None


def table1_rows(run: str | Path, n_routes: int = 25, routes: str = "paper") -> dict:
    """Table I in simulation on a finished twin run, beside the paper's Table I.

    ``routes="paper"`` drives the paper's own 25 start/goal pairs when the release manifest is
    there (else random ones); ``"random"`` draws ``n_routes`` pairs at grid distance >= 3 from
    the run's seed, as ``spikenav routes`` does.
    """
    from ..agent import TrainConfig, _start_world
    from ..experiments.simroutes import RouteSpec, random_routes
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


def _pct(a, b):
    return None if a is None or b in (None, 0) else 100.0 * (a - b) / b


def compare_run(run: str | Path, table1: bool = True) -> dict:
    """Layers, Table II and (optionally) Table I of a twin run beside the paper.

    Returns
    -------
    dict
        ``layers`` (:func:`~spikenav.world.aldrich_check.layer_correlations`), ``rows`` (one per
        table, planner and metric: ``twin``, ``paper``, ``diff_pct``, ``source``), ``run``.

    Raises
    ------
    RunError
        ``run`` is not a finished run, or was not trained in the twin.
    """
    from ..agent import RunError
    from ..io.legacy import import_legacy
    from ..model import load
    from .aldrich import network_path

    run = Path(run)
    if not (run / "model.npz").is_file() or not (run / "config.json").is_file():
        raise RunError(f"{run} is not a finished training run (no model.npz/config.json)")
    try:
        world = json.loads((run / "config.json").read_text())["config"]["world"]
    except (ValueError, KeyError, TypeError):
        raise RunError(f"{run}/config.json is not a readable run configuration") from None
    if world != "aldrich":
        raise RunError(f"{run} was trained in the {world!r} world; the comparison needs --world aldrich")
    model = load(run / "model.npz")
    layers = layer_correlations(model, import_legacy(network_path()))
    rows = []
    for key, row in table2_rows(model).items():
        name, opts = PAPER_TABLE2[key]
        for m in ("length_m", "normalized_cost"):
            rows.append({"table": "II", "planner": paper.LABELS.get(key, key), "key": key, "metric": m,
                         "twin": row[m], "paper": row["paper"][m], "diff_pct": _pct(row[m], row["paper"][m]),
                         "source": f"{run / 'model.npz'}: {row['n']} ordered pairs, planner {name} {opts or ''}".rstrip()})
    if table1:
        for key, row in table1_rows(run).items():
            for m in ("length_m", "normalized_cost"):
                rows.append({"table": "I", "planner": paper.LABELS.get(key, key), "key": key, "metric": m,
                             "twin": row[m], "paper": row["paper"][m], "diff_pct": _pct(row[m], row["paper"][m]),
                             "source": f"{run}: {row['n']} routes driven in the twin ({row['timeouts']} timeouts)"})
    return {"run": str(run), "layers": layers, "rows": rows}


def twin_tables(run: str | Path, table1: bool = True) -> list[dict]:
    """Twin and paper side by side for a report: the ``rows`` of :func:`compare_run`, each
    ``{table, planner, key, metric, twin, paper, diff_pct, source}``; ``source`` says where the
    twin's number comes from (the paper's come from :mod:`spikenav.paper`)."""
    return compare_run(run, table1=table1)["rows"]
