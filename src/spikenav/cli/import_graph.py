"""``spikenav import-graph``: a Nav2 Route Server graph (GeoJSON) as a model."""

from __future__ import annotations

from spikenav.cli.main import finish_parser, print_json, reads_writes_o


def register(sub) -> None:
    """Add the `spikenav import-graph` parser to `sub`."""
    p = sub.add_parser(
        "import-graph",
        help="read a Nav2 route graph (GeoJSON) into a model",
        description="Read a Route Server graph: Point nodes, directed LineString edges with optional "
        "cost (default: length in metres) and per-layer costs in metadata.layers. Node k "
        "(in ascending id order) is waypoint 0,k. Accepts what Nav2's GeoJsonGraphFileLoader "
        "accepts: repeated edge ids, self-loops and parallel edges are kept, each edge its "
        "own synapse; a note line says which were found.",
    )
    p.add_argument("graph", metavar="GRAPH.geojson", help="route graph")
    p.add_argument("-o", "--out", required=True, help="model file to write (.npz)")
    p.add_argument("--layer", default="cost", help="name of the edge-cost layer (default cost)")
    finish_parser(p, run, reads_writes_o("graph"))


def run(args) -> int:
    """Run `spikenav import-graph`; returns the exit code."""
    from spikenav.formats.loadcheck import save_loadable
    from spikenav.formats.nav2.outputs import check_outputs
    from spikenav.model import model_from_geojson

    (out,) = check_outputs([args.out], [args.graph])
    model = model_from_geojson(args.graph, layer=args.layer)
    save_loadable(model, out)  # only what `load` reads back (spikenav.formats.loadcheck)
    g = model.graph
    notes = model.meta["route_graph"]["notes"]
    info = {
        "model": str(out),
        "nodes": g.n_nodes,
        "edges": g.n_edges,
        "layers": list(model.layers.names),
        "notes": notes,
    }
    if args.json:
        print_json(info)
    else:
        print(f"{out}: {g.n_nodes} nodes, {g.n_edges} directed edges, layers {', '.join(model.layers.names)}")
        if notes:
            print(f"note: as Nav2 loads it, the graph has {', '.join(notes)}; each edge is its own synapse")
    return 0
