"""The main job: learn in the simulated park, then every experiment, figure and the report.

``run_demo`` = ``train`` (350 trials) -> Table II on the learned map (all pairs, every planner)
-> Table I in simulation (25 routes driven by every planner) -> adaptation (Fig. 5) ->
learning curve (Fig. 4) -> figures and the HTML report with ``results.json``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from spikenav._util import jsonio
from spikenav._util.atomic import write_text_atomic
from spikenav.core.layers import STANDARD_LAYERS
from spikenav.learning.agent import TrainConfig, start_world, train
from spikenav.model import load
from spikenav.paper import published as paper
from spikenav.paper.evaluation import NamedSpec, evaluate_pairs

TABLE_PLANNERS = ("swp", "astar", "rrtstar", "naive", "dijkstra", "dstar_lite")


def results_row(row: dict) -> dict:
    """A table row for ``results.json``: no per-pair/per-route arrays (those feed the figures).

    ``p_value`` is the headline test (normalized cost vs the SWP, Bonferroni-corrected; None
    for the SWP); ``p_values`` holds it for every metric tested.
    """
    out = {k: v for k, v in row.items() if not isinstance(v, (list, np.ndarray, dict))}
    p = row.get("p_value")
    if isinstance(p, dict):
        out["p_values"] = p
        out["p_value"] = p.get("normalized_cost")
    else:
        out["p_value"] = p
        if isinstance(row.get("p_values"), dict):
            out["p_values"] = row["p_values"]
    return out


#: Extra Table II rows the demo shows: the SWP at delay resolution 10 (closer to the float
#: optimum) and the released A* that produced the paper's A* row.
EXTRA_TABLE2: tuple[NamedSpec, ...] = (
    ("swp_res10", "swp", {"delay_resolution": 10}),
    ("astar_legacy", "astar_legacy", {}),
)


def table2_for(model, planners=TABLE_PLANNERS, min_grid_distance: int = 2, extra=(), pairs=None, progress=None) -> dict:
    """Table II on ``model``: all ordered pairs at grid distance >= ``min_grid_distance`` (or ``pairs``);
    ``progress(key)`` is called after each planner.
    """
    return evaluate_pairs(
        model,
        planners=list(planners) + list(extra),
        min_grid_distance=min_grid_distance,
        pairs=pairs,
        progress=progress,
    )


def run_demo(
    out: str | Path,
    quick: bool = False,
    seed: int = 0,
    trials: int | None = None,
    log: Callable[[str], None] = lambda s: None,
    on_trial=None,
    world: str = "park",
) -> dict:
    """Train in ``out/run_seed{seed}_{trials}trials`` (resumed if it exists), evaluate, report into ``out``.

    ``world``: where to learn and drive (``run_{world}_seed...`` for a world other than the park).
    """
    t0 = time.perf_counter()
    out = Path(out).resolve()
    n_trials = trials if trials is not None else (8 if quick else 350)
    run = out / (f"run_seed{seed}_{n_trials}trials" if world == "park" else f"run_{world}_seed{seed}_{n_trials}trials")
    log(
        f"training {n_trials} trials in the simulated park (seed {seed})"
        if world == "park"
        else f"training {n_trials} trials in the {world} world (seed {seed})"
    )
    t = time.perf_counter()
    train(
        run,
        TrainConfig(trials=n_trials, seed=seed, world=world),
        resume=(run / "config.json").exists(),
        trials=n_trials,
        seed=seed,
        on_trial=on_trial,
    )
    train_s = time.perf_counter() - t
    authors = None
    from spikenav.formats.authors.data import locate

    net = locate("network")
    if net is not None:
        from spikenav.paper.authors import reproduce_all

        log(f"reproducing the paper's tables from the authors' robot data ({net.source}: {net.path.parent})")
        t = time.perf_counter()
        authors = reproduce_all(rrt_seeds=2 if quick else 3)
        authors["seconds"] = time.perf_counter() - t
    else:
        log("the authors' data is not here (not fetched, no ../shared): skipping the reproduction from real robot data")
    results = report_run(run, out, quick=quick, log=log, authors=authors)
    timings = {"train_s": train_s}
    if authors is not None:
        timings["reproduction_s"] = authors["seconds"]
    timings.update(results["settings"]["timings"])
    timings["total_s"] = time.perf_counter() - t0
    results["settings"]["timings"] = timings
    write_text_atomic(out / "results.json", jsonio.dumps(results, indent=1))
    return results


def evaluate_run(
    run: str | Path, quick: bool = False, log: Callable[[str], None] = lambda s: None
) -> tuple[dict, dict]:
    """Every experiment on a finished training run.

    Returns ``(results, full)``: ``results`` is what ``results.json`` holds (planner rows
    without per-pair arrays), ``full`` the same with the arrays the figures need.
    """
    from spikenav.core.layers import Calibration
    from spikenav.paper.adaptation_sim import choose_route, run_adaptation
    from spikenav.paper.learning_sim import learning_curve
    from spikenav.paper.table1_sim import drive_routes, random_routes
    from spikenav.runs.folder import RunError

    run = Path(run)
    if not (run / "model.npz").exists() or not (run / "config.json").exists():
        raise RunError(
            f"{run} is not a finished training run (no model.npz/config.json); run `spikenav train --out {run}`"
        )
    from spikenav.runs.folder import read_run_config

    saved, config, calibration = read_run_config(run, TrainConfig, Calibration)  # checked, one-line errors
    assert isinstance(config, TrainConfig)  # read_run_config builds the class it is given
    model = load(run / "model.npz")
    from spikenav.runs.trialstore import TrialStore

    with TrialStore(run / "trials.sqlite") as store:  # a broken store fails here, before minutes of work
        training = store.summary()
    world, _ = start_world(config)
    rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(3)[2])
    timings = {}

    log("Table II: every ordered pair on the learned map, every planner")
    t = time.perf_counter()
    table2 = table2_for(model, extra=EXTRA_TABLE2)
    timings["table2_s"] = time.perf_counter() - t

    n_routes = 5 if quick else 25
    log(f"Table I: {n_routes} routes driven in the park by every planner")
    t = time.perf_counter()
    routes = random_routes(model, n_routes, rng, min_grid_distance=3)
    table1 = drive_routes(world, model, routes, planners=TABLE_PLANNERS)
    timings["table1_s"] = time.perf_counter() - t

    log("adaptation: an obstacle on a learned route, two updates")
    t = time.perf_counter()
    a_start, a_goal = choose_route(model, rng)
    adaptation = run_adaptation(world, model, calibration, a_start, a_goal, updates=2, seed=config.seed)
    timings["adaptation_s"] = time.perf_counter() - t

    log("learning curve")
    t = time.perf_counter()
    learning = learning_curve(run)
    timings["learning_s"] = time.perf_counter() - t
    results = {
        "table1": {k: results_row(v) for k, v in table1.items()},
        "table2": {k: results_row(v) for k, v in table2.items() if not k.startswith("_")},
        "adaptation": {k: v for k, v in adaptation.items() if k != "changes"}
        | {"changes": [{k: v for k, v in c.items() if k != "per_edge"} for c in adaptation["changes"]]},
        "learning": learning,
        "training": training,
        "paper": {"table1": paper.TABLE1, "table2": paper.TABLE2},
        "settings": {
            "run": str(run),
            "seed": config.seed,
            "trials": config.trials,
            "world": config.world,
            "quick": quick,
            "routes": n_routes,
            "layers": list(STANDARD_LAYERS),
            "table2_min_grid_distance": 2,
            "table1_min_grid_distance": 3,
            "timings": timings,
        },
    }
    full = {"table1": table1, "table2": table2, "adaptation": adaptation, "model": model, "run": run}
    return results, full


def report_run(
    run: str | Path,
    out: str | Path,
    quick: bool = False,
    log: Callable[[str], None] = lambda s: None,
    authors: dict | None = None,
) -> dict:
    """Evaluate a finished run and write ``out/index.html``, figures and ``out/results.json``.

    ``authors`` (from :func:`spikenav.paper.authors.reproduce_all`) adds the
    reproduction from the authors' robot data to the report and to ``results["reproduction"]``.
    """
    from spikenav.report.simulation import build_report

    results, full = evaluate_run(run, quick=quick, log=log)
    if authors is not None:
        results["reproduction"] = {
            "table2": {k: results_row(v) for k, v in authors["table2"].items() if not k.startswith("_")},
            "table1": {k: results_row(v) for k, v in authors.get("table1", {}).items() if not k.startswith("_")},
            "adaptation": {k: v for k, v in authors.get("adaptation", {}).items() if k != "changes"},
            "seconds": authors.get("seconds"),
            "sources": authors.get("sources", {}),
        }
        full["authors"] = authors
    extra = None
    if results["settings"]["world"] == "aldrich":  # the twin: its tables beside the paper's, on one scale
        from spikenav.report.twin import twin_comparison, twin_extra

        log("Aldrich twin beside the paper: layers, Table II, Table I on the paper's routes")
        cmp = twin_comparison(run, table1=not quick)
        results["twin"] = {"layers": cmp["layers"], "rows": cmp["rows"]}
        extra = twin_extra(cmp)
    log("figures and report")
    t = time.perf_counter()
    report_path = build_report(Path(out), results, full, extra=extra)
    results["settings"]["timings"]["report_s"] = time.perf_counter() - t
    results["report"] = str(report_path)
    write_text_atomic(Path(out) / "results.json", jsonio.dumps(results, indent=1))
    return results
