"""``spikenav evaluate`` (Table II on a model) and ``spikenav routes`` (Table I in simulation)."""

from __future__ import annotations

import json
from pathlib import Path

from ..cli import int_in_range, print_json
from ..limits import MAX_ROUTES


def register(sub) -> None:
    p = sub.add_parser("evaluate", help="Table II: every planner on all pairs of a model",
                       description="All ordered pairs at grid distance >= 2 on MODEL, every planner; mean length, mean "
                                   "normalized cost, paired t-tests vs the SWP (Bonferroni).")
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument("--planners", default=None, help="comma-separated planners (default swp,astar,rrtstar,naive,dijkstra,dstar_lite)")
    p.add_argument("--min-grid-distance", type=int_in_range(1, 10**6), default=2, help="minimum Chebyshev distance of a pair (default 2)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run_evaluate)

    r = sub.add_parser("routes", help="Table I in simulation: routes driven by every planner",
                       description="25 random routes (start and goal >= 3 apart) planned on RUN's model and driven in its world.")
    r.add_argument("--run", required=True, help="finished training run directory")
    r.add_argument("--routes", type=int_in_range(1, MAX_ROUTES), default=25, help="number of routes (default 25)")
    r.add_argument("--json", action="store_true", help="machine-readable output")
    r.set_defaults(func=run_routes)


def run_evaluate(args) -> int:
    from ..experiments.pipeline import TABLE_PLANNERS, _strip, table2_for
    from ..model import load
    from ..planners.base import PlannerError, available
    from .summary import planner_table

    planners = TABLE_PLANNERS if not args.planners else tuple(s.strip() for s in args.planners.split(",") if s.strip())
    unknown = [p for p in planners if p not in available()]
    if unknown:
        raise PlannerError(f"unknown planner {unknown[0]!r}; choose from {', '.join(available())}")
    model = load(args.model)
    res = {k: _strip(v) for k, v in table2_for(model, planners, args.min_grid_distance).items() if not k.startswith("_")}
    if args.json:
        print_json(res)
    else:
        from .summary import console

        console().print(planner_table(f"Table II on {args.model}", res,
                                      [("n", "n"), ("length_m", "length m"), ("normalized_cost", "norm. cost"), ("p_value", "p vs SWP")]))
    return 0


def run_routes(args) -> int:
    import numpy as np

    from ..agent import RunError, TrainConfig, _start_world
    from ..experiments.pipeline import TABLE_PLANNERS, _strip
    from ..experiments.simroutes import drive_routes, random_routes
    from ..model import load
    from .summary import planner_table

    run = Path(args.run)
    if not (run / "model.npz").exists() or not (run / "config.json").exists():
        raise RunError(f"{run} is not a finished training run (no model.npz/config.json)")
    if args.routes < 1:
        raise RunError("--routes must be >= 1")
    config = TrainConfig(**json.loads((run / "config.json").read_text())["config"])
    model = load(run / "model.npz")
    world, _ = _start_world(config)
    rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(3)[2])
    res = {k: _strip(v) for k, v in drive_routes(world, model, random_routes(model, args.routes, rng), TABLE_PLANNERS).items()}
    if args.json:
        print_json(res)
    else:
        from .summary import console

        console().print(planner_table("Table I (simulation)", res,
                                      [("n", "n"), ("length_m", "length m"), ("normalized_cost", "norm. cost"), ("charge_As", "charge A s"),
                                       ("mean_current_A", "current A"), ("obstacle_pct", "obstacle %"), ("slope_deg", "slope deg"),
                                       ("p_value", "p vs SWP")]))
    return 0
