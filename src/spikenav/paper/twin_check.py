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
from typing import Any

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.paper import published as paper
from spikenav.worlds.aldrich.fit import driven_edges, node_means

#: Layers compared with the authors' map (blocked is set by timeouts, not by a reading).
COMPARED = ("current", "obstacle", "slope")
#: Table II with the paper's settings: planner key -> (planner, options) as evaluate runs them.
PAPER_TABLE2: dict[str, tuple[str, dict[str, Any]]] = {
    "swp": ("swp", {"readout": "legacy"}),
    "astar": ("astar_legacy", {}),
    "naive": ("naive", {"legacy": True}),
}
#: Table I planners: the paper's RRT*, A* and SWP as the released code ran them.
PAPER_TABLE1: dict[str, tuple[str, dict[str, Any]]] = {
    "rrtstar": ("rrtstar", {}),
    "astar": ("astar_legacy", {}),
    "swp": ("swp", {"readout": "legacy"}),
}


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
        layer -> ``{"r", "n_edges", "ceiling_r"}`` over the edges both drove (values off the
        initial 1), plus ``"edges_both"``. ``ceiling_r`` is the highest r that any map with one
        value for all edges into a waypoint can reach: the text's E-prop rule moves every delay
        into a waypoint by the same step, so that is every map it learns. It is the r of the
        authors' layer with its own mean per waypoint (the conditional mean maximises r).
    """
    if model.graph.n_edges != real_model.graph.n_edges or not np.array_equal(
        model.graph.indices, real_model.graph.indices
    ):
        from spikenav.worlds.park.config import WorldError

        raise WorldError("the model was not learned on the Aldrich twin (its graph differs from the authors')")
    mine = {k: np.asarray(model.layers[k]) for k in COMPARED}
    real = {k: np.asarray(real_model.layers[k]) for k in COMPARED}
    both = driven_edges(mine) & driven_edges(real)
    out: dict[str, Any] = {"edges_both": int(both.sum())}
    for k in COMPARED:
        a, b = mine[k][both], real[k][both]
        r = float(np.corrcoef(a, b)[0, 1]) if both.sum() > 2 and a.std() > 0 and b.std() > 0 else float("nan")
        g = real_model.graph
        per_node = node_means(g.edge_dst, real[k], both, g.n_nodes)[g.edge_dst][both]
        ceiling = (
            float(np.corrcoef(per_node, b)[0, 1])
            if both.sum() > 2 and per_node.std() > 0 and b.std() > 0
            else float("nan")
        )
        out[k] = {"r": r, "n_edges": int(both.sum()), "ceiling_r": ceiling}
    return out


def table2_rows(model, min_grid_distance: int = 2) -> dict:
    """Table II with the paper's settings on ``model``: planner key -> row (with ``paper``)."""
    from spikenav.paper.evaluation import evaluate_pairs

    specs = [(k, name, dict(opts)) for k, (name, opts) in PAPER_TABLE2.items()]
    res = evaluate_pairs(model, planners=specs, min_grid_distance=min_grid_distance, keep_per_pair=False)
    rows = {
        k: {m: res[k][m] for m in ("n", "length_m", "normalized_cost")} | {"paper": dict(paper.TABLE2[k])}
        for k in PAPER_TABLE2
    }
    return rows


def paper_routes(model) -> list | None:
    """The paper's 25 Table I start/goal pairs, from the authors' release manifest (None if absent).

    The complete release lists its route logs ``pathanalysis/paths/PLANNER_R-C_R-C.txt`` in
    ``MANIFEST.tsv``; the routes of Table I are those outside ``INCOMPLETE/`` and ``too_short/``.
    """
    from spikenav.formats.authors.data import aldrich_dir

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
    from spikenav.learning.agent import TrainConfig, start_world
    from spikenav.model import load
    from spikenav.paper.table1_sim import RouteSpec, random_routes

    run = Path(run)
    config = TrainConfig(**json.loads((run / "config.json").read_text())["config"])
    model = load(run / "model.npz")
    world, _ = start_world(config)
    rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(3)[2])
    pairs = paper_routes(model) if routes == "paper" else None
    if pairs:
        specs = [RouteSpec(s, g, int(rng.integers(2**31))) for s, g in pairs]
    else:
        specs = random_routes(model, n_routes, rng)
    planners = list(PAPER_TABLE1)
    opts = {k: o for k, (_, o) in PAPER_TABLE1.items() if o}
    res = _drive(world, model, specs, planners, opts)
    return {
        k: {m: res[k][m] for m in ("n", "length_m", "normalized_cost", "obstacle_pct", "slope_deg", "timeouts")}
        | {"paper": dict(paper.TABLE1[k])}
        for k in planners
    }


def _drive(world, model, specs, planners, opts):
    from spikenav.paper.table1_sim import drive_routes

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


def _beside_paper(table: str, key: str, metric: str, row: dict, source: str) -> dict:
    """One metric of one planner's row of the twin beside the paper's value (a row of ``compare_run``)."""
    return {
        "table": table,
        "planner": paper.LABELS.get(key, key),
        "key": key,
        "metric": metric,
        "twin": row[metric],
        "paper": row["paper"][metric],
        "diff_pct": _pct(row[metric], row["paper"][metric]),
        "source": source,
    }


def compare_run(run: str | Path, table1: bool = True) -> dict:
    """Layers, Table II and (optionally) Table I of a twin run beside the paper.

    Returns
    -------
    dict
        ``layers`` (:func:`~spikenav.paper.twin_check.layer_correlations`), ``rows`` (one per
        table, planner and metric: ``twin``, ``paper``, ``diff_pct``, ``source``), ``run``, and
        ``table2_filled_in``: Table II on the run's map after the authors' fill-in (as the
        paper's was measured; ``filled_in``, ``diff_pct``) beside the map as learned (``learned``).

    Raises
    ------
    RunError
        ``run`` is not a finished run, or was not trained in the twin.
    """
    from spikenav.model import import_legacy, load
    from spikenav.runs.folder import RunError
    from spikenav.worlds.aldrich.twin import network_path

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
        source = f"{run / 'model.npz'}: {row['n']} ordered pairs, planner {name} {opts or ''}".rstrip()
        rows += [_beside_paper("II", key, m, row, source) for m in ("length_m", "normalized_cost")]
    filled = [
        {
            "planner": paper.LABELS.get(key, key),
            "key": key,
            "metric": m,
            "filled_in": row[m],
            "learned": next(r["twin"] for r in rows if r["key"] == key and r["metric"] == m),
            "paper": row["paper"][m],
            "diff_pct": _pct(row[m], row["paper"][m]),
        }
        for key, row in table2_rows(model.fill_unlearned()).items()
        for m in ("length_m", "normalized_cost")
    ]
    if table1:
        for key, row in table1_rows(run).items():
            source = f"{run}: {row['n']} routes driven in the twin ({row['timeouts']} timeouts)"
            rows += [_beside_paper("I", key, m, row, source) for m in ("length_m", "normalized_cost")]
    return {"run": str(run), "layers": layers, "rows": rows, "table2_filled_in": filled}


def twin_tables(run: str | Path, table1: bool = True) -> list[dict]:
    """Twin and paper side by side for a report: the ``rows`` of :func:`compare_run`, each
    ``{table, planner, key, metric, twin, paper, diff_pct, source}``; ``source`` says where the
    twin's number comes from (the paper's come from :mod:`spikenav.paper.published`).
    """
    return compare_run(run, table1=table1)["rows"]


# ---------------------------------------------------------------------- the schedule bound
def learning_operator(model, seed: int, trials: int = 350, trace: str = "text", legs: str = "own"):
    """The learned map as a linear function of per-leg readings, for one trial schedule.

    ``trials`` Levy-flight goals (:func:`spikenav.learning.explore.levy_goal`, the run's generator
    ``seed``) are planned with the SWP on ``model``'s map (a stand-in for the map being
    learned) and "driven" as planned; every E-prop update (:func:`spikenav.learning.eprop.update`'s
    rule ``trace``, each waypoint paired with its own leg or the previous one, ``legs``) is
    recorded as a weight on the directed edge of the leg whose reading it used. Then, for
    readings ``m`` (one per directed edge, as cost), the learned value of edge ``e`` is
    ``w0[e] + (W @ m)[e]`` (``w0``: the weight left on the initial delay 1).

    Returns
    -------
    (W, w0) : scipy.sparse.csr_matrix (n_edges, n_edges), ndarray (n_edges,)
    """
    import scipy.sparse as sp

    from spikenav.core.layers import STANDARD_LAYERS
    from spikenav.learning.eprop import eligibility
    from spikenav.learning.explore import levy_goal

    g = model.graph
    planner = model.planner("swp", [k for k in STANDARD_LAYERS if k in model.layers])
    rng = np.random.default_rng(seed)
    node = int(rng.integers(g.n_nodes))
    hist: list[list[Any]] = [[] for _ in range(g.n_edges)]
    for _ in range(int(trials)):
        goal = levy_goal(g, node, rng)
        plan = planner.plan(node, goal)
        e = eligibility(plan.first_spike, plan.steps)
        path = plan.nodes
        leg = [g.edge_id(a, b) for a, b in zip(path[:-1], path[1:])]
        for k, i in enumerate(path[1:]):
            used = leg[k - 1] if legs == "previous" and k > 0 else leg[k]
            for p in range(g.in_indptr[i], g.in_indptr[i + 1]):
                ed = int(g.in_edges[p])
                rate = 0.5 * (e[g.edge_src[ed]] if trace == "released" else e[i])
                if rate > 0:
                    hist[ed].append((rate, used))
        node = goal
    rows, cols, vals = [], [], []
    w0 = np.ones(g.n_edges)
    for ed, h in enumerate(hist):
        keep = 1.0
        for rate, used in reversed(h):
            rows.append(ed)
            cols.append(used)
            vals.append(rate * keep)
            keep *= 1.0 - rate
        w0[ed] = keep
    return sp.csr_matrix((vals, (rows, cols)), shape=(g.n_edges, g.n_edges)), w0


def schedule_estimate(
    real_model,
    trace: str = "text",
    legs: str = "own",
    fit_seeds=range(10, 16),
    test_seeds=(101, 102, 103),
    damp: float = 0.3,
    trials: int = 350,
) -> dict:
    """How closely a twin with ideal readings learns the authors' layers on its own schedules.

    Two choices of readings (one per directed leg, as cost), each learned through the
    ``test_seeds`` schedules (:func:`learning_operator`) and correlated with the authors' layer
    over the edges both drove (covered with weight > 0.3):

    * ``node_r``: the reading of every leg into a waypoint is the authors' node mean there
      (harmonic fill where silent), the best a node-constant world gives;
    * ``free_r``: free per-leg readings fitted (least squares, ``damp``-ed about the mean)
      through the mean operator of the ``fit_seeds`` schedules (``fit_r``: on those), which
      shows how much of the authors' per-edge detail is their own schedule's.

    Neither is a strict bound (the twin's smooth terrain does a little better than both on
    slope); see docs/modelling.md, "E-prop: whose eligibility trace". Returns layer ->
    ``{"node_r", "free_r", "fit_r"}``.
    """
    from scipy.sparse.linalg import lsqr

    from spikenav.worlds.aldrich.fit import harmonic_fill, node_means

    g = real_model.graph
    ops = [learning_operator(real_model, s, trials, trace, legs) for s in fit_seeds]
    W = sum((w for w, _ in ops[1:]), ops[0][0]) / len(ops)  # (summed from the first: a sparse matrix, not 0)
    w0 = sum((v for _, v in ops[1:]), ops[0][1]) / len(ops)
    tests = [learning_operator(real_model, s, trials, trace, legs) for s in test_seeds]
    vals = {k: np.asarray(real_model.layers[k], float) for k in COMPARED}
    drv = driven_edges(vals)

    def fresh(m, y):
        rs = []
        for Wt, w0t in tests:
            f = w0t + Wt @ m
            cov = drv & (np.asarray(Wt.sum(1)).ravel() > 0.3)
            rs.append(float(np.corrcoef(f[cov], y[cov])[0, 1]))
        return float(np.mean(rs))

    out = {}
    for k in COMPARED:
        y = vals[k]
        mu = float(y[drv].mean())
        A = W[drv]
        m = mu + lsqr(A, (y - w0)[drv] - A @ np.full(len(y), mu), damp=damp)[0]
        nm = harmonic_fill(g.edge_src, g.edge_dst, node_means(g.edge_dst, y, drv, g.n_nodes))
        out[k] = {
            "node_r": fresh(nm[g.edge_dst], y),
            "free_r": fresh(m, y),
            "fit_r": float(np.corrcoef((w0 + W @ m)[drv], y[drv])[0, 1]),
        }
    return out
