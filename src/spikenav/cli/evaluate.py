"""``spikenav evaluate`` (Table II on a model) and ``spikenav routes`` (Table I in simulation).

``evaluate --scheduler serial|local|ADDRESS`` (or ``--grid N``) runs the exhaustive evaluation
of :mod:`spikenav.paper.exhaustive` instead: every ordered pair for the tree planners,
split by source nodes into tasks, with the same numbers whatever the scheduler.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from spikenav.cli.main import int_in_range, print_json
from spikenav.core.limits import MAX_DELAY_RESOLUTION, MAX_ROUTES

if TYPE_CHECKING:  # the evaluation engine is imported when a command runs (the CLI starts fast)
    from spikenav.paper.evaluation import PlannerSpec


def register(sub) -> None:
    """Add the `spikenav evaluate` and `spikenav routes` parsers to `sub`."""
    p = sub.add_parser(
        "evaluate",
        help="Table II: every planner on all pairs of a model",
        description="All ordered pairs at grid distance >= 2 on MODEL, every planner; mean length, mean "
        "normalized cost, paired t-tests vs the SWP (Bonferroni).",
    )
    _add_evaluation_options(p)
    _add_exhaustive_options(p)
    _add_sample_options(p)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run_evaluate)
    _add_routes(sub)


def _add_evaluation_options(p) -> None:
    """What is evaluated: the map, the planners, the pairs' distance and the readout."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--model", help="model file (.npz)")
    src.add_argument(
        "--grid",
        type=int_in_range(2, 1000),
        default=None,
        help="exhaustive evaluation of a generated N x N map with seeded random costs (see --grid-seed)",
    )
    p.add_argument(
        "--planners",
        default=None,
        help="comma-separated planners (default swp,astar,rrtstar,naive,dijkstra,dstar_lite; "
        "exhaustive: swp,dijkstra,naive)",
    )
    p.add_argument(
        "--min-grid-distance",
        type=int_in_range(1, 10**6),
        default=2,
        help="minimum Chebyshev distance of a pair (default 2)",
    )
    p.add_argument(
        "--readout",
        choices=("causal", "legacy"),
        default="causal",
        help="causal (default): the SWP's least-delay trace-back and naive = the shortest route; legacy: "
        "the released code as reproduce table2 runs it, the SWP's earliest-neighbour trace-back and "
        "naive = the released A* on the untrained map",
    )


def _add_exhaustive_options(p) -> None:
    """How the exhaustive evaluation runs: the scheduler, its workers and tasks, the --grid map."""
    p.add_argument(
        "--scheduler",
        default=None,
        help="exhaustive evaluation split by source nodes: serial (in-process), local (a LocalCluster) "
        "or a Dask scheduler address such as tcp://host:8786",
    )
    p.add_argument(
        "--workers", type=int_in_range(1, 1024), default=None, help="workers of a local cluster (default: one per core)"
    )
    p.add_argument(
        "--chunk-size", type=int_in_range(1, 10**7), default=None, help="sources per task (exhaustive; default 64)"
    )
    p.add_argument(
        "--grid-seed", type=int_in_range(0, 2**63 - 1), default=0, help="seed of the --grid map's costs (default 0)"
    )
    p.add_argument(
        "--delay-resolution",
        type=int_in_range(1, MAX_DELAY_RESOLUTION),
        default=1,
        help="SWP delay resolution (exhaustive; default 1)",
    )


def _add_sample_options(p) -> None:
    """Seeded random pairs instead of all (large maps)."""
    p.add_argument(
        "--pairs",
        type=int_in_range(1, 10**7),
        default=None,
        help="evaluate N seeded random pairs instead of all (large maps, e.g. an imported Nav2 map)",
    )
    p.add_argument("--pairs-seed", type=int_in_range(0, 2**63 - 1), default=0, help="seed of --pairs (default 0)")


def _add_routes(sub) -> None:
    r = sub.add_parser(
        "routes",
        help="Table I in simulation: routes driven by every planner",
        description="25 random routes (start and goal >= 3 apart) planned on RUN's model and driven in its world.",
    )
    r.add_argument("--run", required=True, help="finished training run directory")
    r.add_argument("--routes", type=int_in_range(1, MAX_ROUTES), default=25, help="number of routes (default 25)")
    r.add_argument(
        "--paper",
        action="store_true",
        help="the paper's Table I instead: its 25 start/goal pairs (from the authors' release, else random "
        "ones) and its planners (RRT*, the released A*, the SWP with the released trace-back), beside "
        "the published values",
    )
    r.add_argument("--json", action="store_true", help="machine-readable output")
    r.set_defaults(func=run_routes)


def run_evaluate(args) -> int:
    """Run `spikenav evaluate` (Table II on a model, or the exhaustive evaluation); returns the exit code.

    Raises
    ------
    PlannerError
        If ``--planners`` names a planner that is not registered.
    """
    from spikenav.cli.summary import planner_table
    from spikenav.model import load
    from spikenav.paper.pipeline import TABLE_PLANNERS, results_row, table2_for
    from spikenav.planners.base import PlannerError, available

    if args.scheduler is not None or args.grid is not None:
        return run_exhaustive(args)
    planners = TABLE_PLANNERS if not args.planners else tuple(s.strip() for s in args.planners.split(",") if s.strip())
    unknown = [p for p in planners if p not in available()]
    if unknown:
        raise PlannerError(f"unknown planner {unknown[0]!r}; choose from {', '.join(available())}")
    model = load(args.model)
    pairs = None
    if args.pairs is not None:
        from spikenav.paper.evaluation import sample_pairs

        pairs = sample_pairs(model.graph, args.pairs, args.min_grid_distance, args.pairs_seed)
    from spikenav.cli.progress import progress_bar
    from spikenav.paper.evaluation import run_specs

    specs = _with_readout(planners, args.readout)
    with progress_bar("planners", len(run_specs(specs)), enabled=not args.json) as update:
        table = table2_for(model, specs, args.min_grid_distance, pairs=pairs, progress=lambda key: update(status=key))
    res = {k: results_row(v) for k, v in table.items() if not k.startswith("_")}
    if args.json:
        print_json(res)
    else:
        from spikenav.cli.summary import console

        console().print(
            planner_table(
                f"Table II on {args.model}",
                res,
                [("n", "n"), ("length_m", "length m"), ("normalized_cost", "norm. cost"), ("p_value", "p vs SWP")],
            )
        )
    return 0


def _with_readout(planners, readout: str) -> list:
    """Planner specs for ``evaluate_pairs``: with ``legacy``, the SWP uses the released trace-back
    and ``naive`` is the paper's Naive (the released A* on the untrained map), as in
    ``reproduce table2``; with ``causal`` the planners run with their defaults.
    """
    if readout != "legacy":
        return list(planners)
    specs: list[PlannerSpec] = []
    for name in planners:
        if name == "swp":
            specs.append(("swp", {"readout": "legacy"}))
        elif name == "naive":
            specs.append(("naive", {"legacy": True}))
        else:
            specs.append(name)
    return specs


def run_exhaustive(args) -> int:
    """Every ordered pair for the tree planners, chunked by source, on the chosen scheduler."""
    import time

    from spikenav.cli.progress import progress_bar
    from spikenav.model import load
    from spikenav.paper.evaluation import PAPER_LAYERS
    from spikenav.paper.exhaustive import (
        DEFAULT_CHUNK,
        TREE_PLANNERS,
        check_planners,
        evaluate_exhaustive,
        synthetic_model,
    )
    from spikenav.sweep.scheduler import check_scheduler, open_client

    if getattr(args, "readout", "causal") == "legacy":
        from spikenav.core.errors import QueryError

        raise QueryError(
            "--readout legacy needs the pair-by-pair evaluation (drop --scheduler/--grid): the "
            "exhaustive evaluation reads every path from the shortest-path tree"
        )
    scheduler = check_scheduler(args.scheduler or "serial", args.workers)
    planners = check_planners(
        TREE_PLANNERS if not args.planners else [s.strip() for s in args.planners.split(",") if s.strip()]
    )
    model = synthetic_model(args.grid, args.grid_seed) if args.grid is not None else load(args.model)
    if not model.graph.is_grid():
        from spikenav.core.errors import QueryError

        raise QueryError(
            "the exhaustive evaluation filters pairs by grid distance, which a route graph does not "
            "have: drop --scheduler (the pair-by-pair evaluation counts edges between nodes instead)"
        )
    layers = PAPER_LAYERS if set(PAPER_LAYERS) <= set(model.layers.names) else None  # e.g. an imported map's
    costmap = model.costmap(layers, args.delay_resolution)
    chunk = args.chunk_size or DEFAULT_CHUNK
    n_tasks = len(planners) * -(-model.graph.n_nodes // max(1, chunk))
    t0 = time.perf_counter()
    with (
        open_client(scheduler, args.workers) as client,
        progress_bar("exhaustive chunks", n_tasks, enabled=not args.json) as update,
    ):
        res = evaluate_exhaustive(
            model.graph,
            costmap,
            planners,
            args.min_grid_distance,
            chunk,
            client=client,
            on_chunk=lambda done, total: update(),
        )
    wall = time.perf_counter() - t0
    source = f"--grid {args.grid} (seed {args.grid_seed})" if args.grid is not None else args.model
    res["_meta"].update({"map": source, "scheduler": scheduler, "workers": args.workers, "wall_s": wall})
    if args.json:
        print_json(res)
    else:
        from spikenav.cli.summary import console, planner_table

        meta = res["_meta"]
        console().print(
            planner_table(
                f"Exhaustive evaluation of {source}: {meta['n_pairs']} ordered pairs",
                res,
                [
                    ("n", "n"),
                    ("length_m", "length m"),
                    ("length_m_sd", "sd"),
                    ("normalized_cost", "norm. cost"),
                    ("normalized_cost_sd", "sd"),
                    ("unreachable", "unreachable"),
                ],
            )
        )
        print(f"{meta['n_chunks']} chunks of {meta['chunk_size']} sources per planner, {scheduler}: {wall:.1f} s")
    return 0


def run_routes(args) -> int:
    """Run `spikenav routes`: Table I in simulation on a finished training run; returns the exit code.

    Raises
    ------
    RunError
        If the run has no ``model.npz``/``config.json`` or ``--routes`` is below 1.
    """
    import numpy as np

    from spikenav.cli.summary import TABLE1_COLUMNS, planner_table
    from spikenav.learning.agent import TrainConfig, start_world
    from spikenav.model import load
    from spikenav.paper.pipeline import TABLE_PLANNERS, results_row
    from spikenav.paper.table1_sim import drive_routes, random_routes
    from spikenav.runs.folder import RunError

    run = Path(args.run)
    if not (run / "model.npz").exists() or not (run / "config.json").exists():
        raise RunError(f"{run} is not a finished training run (no model.npz/config.json)")
    if args.routes < 1:
        raise RunError("--routes must be >= 1")
    if args.paper:
        from spikenav.paper.twin_check import table1_rows

        res = table1_rows(run, n_routes=args.routes)
        if args.json:
            print_json(res)
        else:
            from spikenav.cli.summary import console

            console().print(
                planner_table(
                    "Table I (simulation, the paper's routes and planners; paper in brackets)",
                    res,
                    [
                        ("n", "n"),
                        ("length_m", "length m"),
                        ("normalized_cost", "norm. cost"),
                        ("obstacle_pct", "obstacle %"),
                        ("slope_deg", "slope deg"),
                        ("timeouts", "timeouts"),
                    ],
                    {k: v["paper"] for k, v in res.items()},
                )
            )
        return 0
    from spikenav.core.layers import Calibration
    from spikenav.runs.folder import read_run_config

    _, config, _ = read_run_config(run, TrainConfig, Calibration)  # checked: one-line errors
    assert isinstance(config, TrainConfig)  # read_run_config builds the class it is given
    model = load(run / "model.npz")
    world, _ = start_world(config)
    rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(3)[2])
    res = {
        k: results_row(v)
        for k, v in drive_routes(world, model, random_routes(model, args.routes, rng), TABLE_PLANNERS).items()
    }
    if args.json:
        print_json(res)
    else:
        from spikenav.cli.summary import console

        console().print(
            planner_table(
                "Table I (simulation)",
                res,
                TABLE1_COLUMNS,
            )
        )
    return 0
