"""``spikenav show``: draw a model's map (waypoints, removed cells, learned cost per edge)."""

from __future__ import annotations

from spikenav.cli.main import finish_parser, print_json, reads_writes_o


def register(sub) -> None:
    """Add the `spikenav show` parser to `sub`."""
    p = sub.add_parser(
        "show",
        help="draw a model's map to SVG or PNG",
        description="Draw the map of a model file: waypoints at their positions (metres), removed grid "
        "cells (x), and each edge coloured by its learned cost (the combined default layers, "
        "or one raw layer); edges never driven are grey; a metre scale bar.",
    )
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument(
        "--layer", default=None, help="colour by this raw layer (default: current+obstacle+slope+blocked combined)"
    )
    p.add_argument(
        "-o", "--out", required=True, metavar="OUT.svg|OUT.png", help="figure to write (replaced atomically)"
    )
    p.add_argument("--title", default=None, help="figure title")
    finish_parser(p, run, reads_writes_o("model"))


def run(args) -> int:
    """Run `spikenav show`; returns the exit code."""
    from spikenav.model import load
    from spikenav.report.mapfigure import check_output, show_figure, write

    check_output(args.out)
    model = load(args.model)
    if args.layer is not None:
        model.layers.index(args.layer)  # LayerError names the layers there are
    path = write(show_figure(model, args.layer, args.title), args.out)
    info = {
        "figure": str(path),
        "waypoints": model.graph.n_nodes,
        "edges": model.graph.n_edges,
        "layer": args.layer or ",".join(model.costmap(None).layers),
    }
    if args.json:
        print_json(info)
    else:
        print(f"figure: {path} ({info['waypoints']} waypoints, {info['edges']} edges, colour: {info['layer']})")
    return 0
