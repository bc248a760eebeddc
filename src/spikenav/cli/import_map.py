"""``spikenav import-map``: a Nav2 map_server map (YAML + image) as a grid model."""

from __future__ import annotations

from spikenav._util.outpolicy import Declaration, Output, declare
from spikenav.cli.main import int_in_range, print_json
from spikenav.cli.plan import add_inflation_options, inflation_of


def register(sub) -> None:
    """Add the `spikenav import-map` parser to `sub`."""
    p = sub.add_parser(
        "import-map",
        help="read a Nav2 map (YAML + PGM/PNG) into a grid model",
        description="Read a Nav2 map_server map (any mode: trinary, scale, raw) into an 8-connected "
        "grid model: occupied cells are removed, occupancy between free and occupied "
        "becomes a cost layer (1 + occupancy / 11 of the cell entered).",
    )
    p.add_argument("map", metavar="MAP.yaml", help="map_server YAML")
    p.add_argument("-o", "--out", required=True, help="model file to write (.npz)")
    p.add_argument(
        "--unknown",
        default="blocked",
        choices=("blocked", "free"),
        help="unknown cells: removed (default) or free (cost 1)",
    )
    p.add_argument("--layer", default="occupancy", help="name of the occupancy cost layer (default occupancy)")
    p.add_argument(
        "--mask",
        action="append",
        default=[],
        metavar="NAME=FILE.yaml",
        help="a further cost layer from a map of the same size (occupied = cost 10)",
    )
    p.add_argument(
        "--keepout",
        action="append",
        default=[],
        metavar="NAME=FILE.yaml",
        help="a keepout filter mask: its occupied cells are removed, the rest becomes layer NAME",
    )
    p.add_argument(
        "--speed",
        action="append",
        default=[],
        metavar="NAME=FILE.yaml",
        help="a speed filter mask (percent): layer NAME costs min(10, 100 / percent), 0 = no limit",
    )
    p.add_argument(
        "--downsample",
        type=int_in_range(1, 1000),
        default=1,
        metavar="K",
        help="plan on blocks of K x K pixels: a block is a waypoint only if all its pixels are "
        "traversable, and costs its costliest pixel (for maps larger than the memory holds)",
    )
    p.add_argument(
        "--costs",
        default="metric",
        choices=("metric", "cell"),
        help="metric (default): a move costs its length in metres times the cell cost; cell: the cell's cost",
    )
    add_inflation_options(p)  # Nav2's inflation layer (commands/plan.py, maps/inflation.py)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    declare(p, declared)


def map_files(yaml_path) -> list:
    """A map YAML and the image it names (just the YAML when it cannot be read: the import says why)."""
    from spikenav.formats.nav2.map_server import MapError, read_yaml

    try:
        return [yaml_path, read_yaml(yaml_path).image]
    except (MapError, OSError, ValueError):
        return [yaml_path]


def declared(args) -> Declaration:
    """Reads the YAML, its image, every mask's YAML and image; writes -o."""
    specs = [*args.mask, *args.keepout, *args.speed]
    masks = [s.partition("=")[2].strip() for s in specs if s.partition("=")[2].strip()]
    inputs = [f for y in [args.map, *masks] for f in map_files(y)]
    return Declaration(inputs, [Output(args.out, "-o")])


def run(args) -> int:
    """Run `spikenav import-map`; returns the exit code."""
    from spikenav.formats.loadcheck import save_grid_loadable
    from spikenav.formats.nav2.gridmodel import grid_from_map, parse_mask
    from spikenav.formats.nav2.outputs import check_outputs

    masks = (
        [parse_mask(s, "cost") for s in args.mask]
        + [parse_mask(s, "keepout") for s in args.keepout]
        + [parse_mask(s, "speed") for s in args.speed]
    )
    inputs = [args.map] + [str(m[1]) for m in masks]
    (out,) = check_outputs([args.out], inputs)
    # the map is stored as a grid (per-cell arrays); the graph is built when the model is loaded to plan
    gm = grid_from_map(
        args.map,
        unknown=args.unknown,
        layer=args.layer,
        masks=masks,
        downsample=args.downsample,
        costs=args.costs,
        inflation=inflation_of(args),
    )
    save_grid_loadable(gm, out)  # only what `load` reads back (spikenav.formats.loadcheck)
    (rows, cols), nodes, edges = gm.shape, gm.n_nodes, gm.n_edges
    info = {
        "model": str(out),
        "rows": rows,
        "cols": cols,
        "nodes": nodes,
        "edges": edges,
        "layers": list(gm.layers),
        "resolution": gm.meta["map"]["resolution"],
        "origin": gm.meta["map"]["origin"],
        "downsample": args.downsample,
        "storage": "grid",
    }
    if args.json:
        print_json(info)
    else:
        print(f"{out}: {cols}x{rows} map, {nodes} nodes, {edges} edges, layers {', '.join(gm.layers)}")
    return 0
