"""``spikenav export-graph``: a model as a Nav2 Route Server graph (GeoJSON)."""

from __future__ import annotations

from spikenav.cli.main import finish_parser, print_json, reads_writes_o


def register(sub) -> None:
    """Add the `spikenav export-graph` parser to `sub`."""
    p = sub.add_parser(
        "export-graph",
        help="write a model as a Nav2 route graph (GeoJSON)",
        description="Write the model's waypoints and directed edges as a Route Server graph: edge cost "
        "= the chosen layers' sum (learned costs), metadata.layers = every layer's cost.",
    )
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument("-o", "--out", required=True, help="GeoJSON file to write")
    p.add_argument(
        "--layers", default=None, help="comma-separated layers summed into cost (default: as imported / as plan)"
    )
    finish_parser(p, run, reads_writes_o("model"))


def run(args) -> int:
    """Run `spikenav export-graph`; returns the exit code."""
    from spikenav.formats.nav2.geojson import write_geojson
    from spikenav.formats.nav2.outputs import check_outputs
    from spikenav.model import load

    (out,) = check_outputs([args.out], [args.model])
    model = load(args.model)
    info = write_geojson(model, out, args.layers)
    if args.json:
        print_json(info)
    else:
        print(f"{out}: {info['nodes']} nodes, {info['edges']} edges, cost = {' + '.join(info['layers'])}")
    return 0
