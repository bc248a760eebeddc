"""One sweep cell: train in the park with the cell's parameters, then run its experiments.

:func:`run_cell` is a pure function of ``(params, experiments, settings)``: the one seed in
``params`` drives the world, the agent, the routes and the adaptation, the training run lives
in a private temporary directory, and the returned results are plain JSON (no wall times, NaN
as None), so a cell gives the same bytes in this process, on any Dask worker, and on a retry.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from spikenav.sweep.spec import DEFAULTS, world_overrides

#: Keys dropped from result rows: wall times and bulky per-pair/per-route arrays.
_DROP = {"seconds", "seconds_per_seed", "per_pair", "per_route", "paths", "per_edge", "wall_s", "model", "run"}


def clean(obj):
    """JSON-ready copy: numpy scalars -> numbers, tuples -> lists, NaN/inf -> None, timings dropped."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items() if k not in _DROP}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _param(params: dict, name: str):
    return params.get(name, DEFAULTS[name])


def train_config(params: dict):
    """The training settings of a cell.

    Parameters
    ----------
    params : dict
        Cell parameters; ``seed``, ``trials``, ``tau``, ``delta`` and ``grid`` are used.

    Returns
    -------
    TrainConfig
        Axes the cell does not set keep :data:`~spikenav.sweep.spec.DEFAULTS` / the E-prop defaults.
    """
    from spikenav.learning.agent import TrainConfig

    config = TrainConfig(
        trials=int(_param(params, "trials")),
        seed=int(_param(params, "seed")),
        world_overrides=world_overrides(int(_param(params, "grid"))),
    )
    if params.get("tau") is not None:
        config.tau = float(params["tau"])
    if params.get("delta") is not None:
        config.delta = float(params["delta"])
    return config


def run_cell(params: dict, experiments, settings: dict) -> dict:
    """Train with ``params`` and run ``experiments``; returns ``{experiment: results}`` (JSON).

    Parameters
    ----------
    params : dict
        Axis -> value (see :mod:`spikenav.sweep.spec`); missing axes take their defaults.
    experiments : sequence of str
        Any of ``table2``, ``table1``, ``adaptation``; ``training`` is always reported.
    settings : dict
        ``routes`` (Table I routes) and ``min_grid_distance`` (Table II pairs).

    Returns
    -------
    dict
        ``training`` (trials, timeouts, simulated hours, MSE against the truth), and per
        experiment the planner rows of Table II / Table I or the adaptation summary.
    """
    import json

    from spikenav.core.layers import Calibration
    from spikenav.learning.agent import start_world, train
    from spikenav.model import load
    from spikenav.paper.evaluation import evaluate_pairs

    config = train_config(params)
    layers = list(_param(params, "layers"))
    planners = list(_param(params, "planners"))
    resolution = int(_param(params, "delay_resolution"))
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="spikenav-cell-") as tmp:
        run = Path(tmp) / "run"
        summary = train(run, config)
        model = load(run / "model.npz")
        saved = json.loads((run / "config.json").read_text())
    calibration = {k: Calibration(**v) for k, v in saved["calibration"].items()}
    out["training"] = {
        k: v
        for k, v in summary.to_dict().items()
        if k in ("trials", "timeouts", "sim_hours", "mse_truth_first", "mse_truth_last")
    }
    # the streams after training, as evaluate_run derives them: routes, then the adaptation route
    rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(3)[2])
    if "table2" in experiments:
        rows = evaluate_pairs(
            model,
            planners=planners,
            layers=layers,
            delay_resolution=resolution,
            min_grid_distance=int(settings["min_grid_distance"]),
            keep_per_pair=False,
        )
        out["table2"] = rows  # planner rows plus "_meta" (pairs, layers, delay resolution)
    if "table1" in experiments or "adaptation" in experiments:
        world, _ = start_world(config)
        if "table1" in experiments:
            from spikenav.paper.table1_sim import drive_routes, random_routes

            routes = random_routes(model, int(settings["routes"]), rng, min_grid_distance=3)
            options = {p: {"delay_resolution": resolution} for p in planners} if resolution != 1 else None
            out["table1"] = drive_routes(
                world, model, routes, planners=planners, layers=layers, planner_options=options
            )
        if "adaptation" in experiments:
            from spikenav.paper.adaptation_sim import choose_route, run_adaptation

            start, goal = choose_route(model, rng)
            res = run_adaptation(world, model, calibration, start, goal, updates=2, seed=config.seed, config=config)
            out["adaptation"] = {
                "avoids_obstacle": res["avoids_obstacle"],
                "avoids_after_updates": bool(res["avoids_obstacle"][-1]),
                "edges_changed": [c["edges_changed"] for c in res["changes"]],
                "max_abs_change": [c["max_abs_change"] for c in res["changes"]],
                "path_steps": [len(p) - 1 for p in res["paths"]],
            }
    return clean(out)


def timed_cell(params: dict, experiments, settings: dict) -> dict:
    """The task a scheduler runs: :func:`run_cell` plus where and how long (kept apart from results)."""
    import socket

    t0 = time.perf_counter()
    results = run_cell(params, experiments, settings)
    return {"results": results, "wall_s": time.perf_counter() - t0, "worker": f"{socket.gethostname()}:{os.getpid()}"}
