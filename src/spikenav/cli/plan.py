"""``spikenav plan``: plan one route on a model."""

from __future__ import annotations

import argparse

from spikenav._util.outpolicy import Declaration, Output, declare
from spikenav.cli.main import add_delay_resolution, print_json
from spikenav.core.limits import REFIRES_AUTO_MAX_NODES
from spikenav.planners.base import available
from spikenav.swp import BACKENDS


def register(sub) -> None:
    """Add the `spikenav plan` parser to `sub`."""
    p = sub.add_parser(
        "plan", help="plan a route on a model", description="Plan a route from START to GOAL on a model file."
    )
    p.add_argument("--model", required=True, help="model file (.npz, see `spikenav import-legacy`)")
    p.add_argument(
        "--start",
        required=True,
        type=_place,
        help="start waypoint ROW,COL (on an imported route graph also its node id); X,Y metres with --frame map",
    )
    p.add_argument("--goal", required=True, type=_place, help="goal waypoint, as --start")
    p.add_argument(
        "--frame",
        default="cells",
        choices=("cells", "map"),
        help="cells: --start/--goal are ROW,COL (default); map: X,Y in metres in the map frame "
        "(origin and yaw of the map YAML)",
    )
    p.add_argument(
        "--costs",
        default=None,
        choices=("metric", "cell"),
        help="metric: a move costs its length in metres times the cell cost; cell: the cost of the cell "
        "entered (default: the model's own; imported Nav2 maps are metric)",
    )
    add_inflation_options(p)
    p.add_argument(
        "--layers", default=None, help="comma-separated cost layers (default current,obstacle,slope,blocked)"
    )
    p.add_argument("--planner", default="swp", help="planner name (default swp)")
    p.add_argument("--readout", default="causal", choices=("causal", "legacy"), help="SWP path readout")
    add_delay_resolution(p)
    p.add_argument(
        "--backend",
        default="engine",
        choices=BACKENDS,
        help="SWP simulator: event engine (default), literal Eqs. 1-4, or Brian2",
    )
    p.add_argument(
        "--figure",
        default=None,
        metavar="OUT.svg|OUT.png",
        help="also draw the route on the map, edges coloured by the chosen layers' combined cost",
    )
    p.add_argument(
        "--refires",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="count the paper's echo re-fires (Eqs. 1-4 with recovery) in the summary; default: on maps "
        f"of at most {REFIRES_AUTO_MAX_NODES:,} neurons (beyond, counting takes far longer than the plan)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Reads the model; writes --figure."""
    return Declaration([args.model], [Output(args.figure, "--figure")] if args.figure else [])


def add_inflation_options(p) -> None:
    """Nav2's inflation layer options (``maps.inflation``), shared by ``plan`` and ``import-map``."""
    g = p.add_argument_group("footprint and inflation (Nav2's inflation layer)")
    num = float
    g.add_argument(
        "--robot-radius",
        type=num,
        default=None,
        metavar="M",
        help="circular footprint radius (m): inscribed = circumscribed radius",
    )
    g.add_argument("--inscribed-radius", type=num, default=None, metavar="M", help="inscribed radius (m)")
    g.add_argument("--circumscribed-radius", type=num, default=None, metavar="M", help="circumscribed radius (m)")
    g.add_argument("--inflation-radius", type=num, default=None, metavar="M", help="inflation radius (m, default 0.55)")
    g.add_argument(
        "--cost-scaling-factor",
        type=num,
        default=None,
        metavar="K",
        help="exponential decay per metre beyond the inscribed radius (default 10)",
    )


def inflation_of(args):
    """The :class:`~spikenav.formats.nav2.inflation.Inflation` of parsed options, or None."""
    from spikenav.formats.nav2.inflation import Inflation

    return Inflation.from_options(
        args.robot_radius,
        args.inscribed_radius,
        args.circumscribed_radius,
        args.inflation_radius,
        args.cost_scaling_factor,
    )


def _place(text: str) -> str:
    """A waypoint or a map-frame point; checked once ``--frame`` is known."""
    try:
        _waypoint(text)
    except argparse.ArgumentTypeError:
        from spikenav.formats.nav2.frame import parse_xy
        from spikenav.formats.nav2.map_server import MapError

        try:
            parse_xy(text, "start")
        except MapError:
            raise argparse.ArgumentTypeError(
                f"a waypoint is ROW,COL (two integers), a route graph's node id, or "
                f"X,Y metres with --frame map, got {text!r}"
            ) from None
    return text


def _waypoint(text: str):
    from spikenav.formats.nav2.waypoints import parse_waypoint

    try:
        return parse_waypoint(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"a waypoint is ROW,COL (two integers) or a route graph's node id, got {text!r}"
        ) from None


def _cells(text: str, what: str):
    try:
        return _waypoint(text)
    except argparse.ArgumentTypeError:
        from spikenav.formats.nav2.map_server import MapError

        raise MapError(f"--{what} {text!r} is not ROW,COL; give --frame map for X,Y in metres") from None


def run(args) -> int:
    """Run `spikenav plan`; returns the exit code."""
    from spikenav.model import load
    from spikenav.planners.base import PlannerError

    if args.planner not in available():
        raise PlannerError(f"unknown planner {args.planner!r}; choose from {', '.join(available())}")
    if args.figure is not None:
        from spikenav.report.mapfigure import check_output

        check_output(args.figure)  # refuse a bad name before planning
    from spikenav.formats.nav2 import frame
    from spikenav.formats.nav2.waypoints import path_edge_ids, path_ids, resolve_waypoint

    infl = inflation_of(args)
    model = load(args.model)
    if args.costs is not None:
        model.meta["costs"] = args.costs
    if infl is not None:
        from spikenav.model import inflate_model

        model = inflate_model(model, infl)
    if args.frame == "map":
        start = frame.node_at_pose(model, *frame.parse_xy(args.start, "start"), "start")
        goal = frame.node_at_pose(model, *frame.parse_xy(args.goal, "goal"), "goal")
    else:
        start, goal = (
            resolve_waypoint(model, _cells(text, what), what)
            for text, what in ((args.start, "start"), (args.goal, "goal"))
        )
    res = model.plan(
        start,
        goal,
        layers=args.layers,
        planner=args.planner,
        readout=args.readout,
        delay_resolution=args.delay_resolution,
        backend=args.backend,
    )
    out = res.to_dict(refires=args.refires)
    out["layers"] = list(model.costmap(args.layers, args.delay_resolution).layers)
    if res.planner == "swp":
        out["backend"] = args.backend
    if args.frame == "map" or "map" in model.meta:
        out["frame"] = "map"
        out["poses"] = frame.route_poses(model, res.nodes)  # metres and radians; "path" keeps the cells
    out["costs"] = "metric" if model.metric else "cell"
    ids = path_ids(model, res.nodes)
    if ids is not None:
        out["path_ids"] = ids  # the route graph's own node ids
        out["edge_ids"] = path_edge_ids(model, res.nodes, args.layers, args.delay_resolution)
    if args.figure is not None:
        from spikenav.report.mapfigure import plan_figure, write

        out["figure"] = str(write(plan_figure(model, res, args.layers, args.delay_resolution), args.figure))
    if args.json:
        print_json(out)
    else:
        print(" -> ".join(str(i) for i in ids) if ids is not None else " -> ".join(f"({r},{c})" for r, c in res.path))
        print(
            f"{len(res.path) - 1} steps, {res.length_m:.2f} m, normalized cost {res.normalized_cost:.2f}, "
            f"delay cost {res.delay_cost}"
            + (
                f", {res.spikes} spikes, {res.synaptic_events} synaptic events"
                if res.planner == "swp"
                else f", {res.edge_relaxations} edge relaxations"
            )
        )
        if ids is not None:
            print("edge ids: " + ", ".join(str(i) for i in out["edge_ids"]))
        if args.figure is not None:
            print(f"figure: {out['figure']}")
    return 0
