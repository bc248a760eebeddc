"""``spikenav export-nir``: write a model's SWP network as a NIR file (see :mod:`spikenav.formats.nir.exporter`).

``spikenav export`` is the same command under its earlier name (:mod:`spikenav.cli.export`).
"""

from __future__ import annotations

from spikenav.cli.main import add_delay_resolution, finish_parser, print_json, reads_writes_o


def add_parser(sub, name: str, help_text: str) -> None:
    """Add the NIR export parser to ``sub`` as command ``name``."""
    p = sub.add_parser(
        name,
        help=help_text,
        description="Write the Spiking Wavefront Planner network of a model file as a NIR graph "
        "(HDF5, readable with nir.read): fire-once IF neurons, one-hot Linear fan-out/fan-in and "
        "one NIR Delay channel per synapse (delay = D * dt), the start stimulus as the Input node. "
        "Read it back with spikenav.from_nir. Modelling choices: docs/nir.md.",
    )
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.nir", help="NIR file to write (replaced atomically)")
    p.add_argument(
        "--layers", default=None, help="comma-separated cost layers (default current,obstacle,slope,blocked)"
    )
    add_delay_resolution(p)
    p.add_argument("--dt", type=float, default=1.0, help="NIR time units per SWP step (default 1)")
    finish_parser(p, run, reads_writes_o("model", "output"))


def register(sub) -> None:
    """Add the `spikenav export-nir` parser to `sub`."""
    add_parser(sub, "export-nir", "export a model's SWP network to NIR")


def run(args) -> int:
    """Run `spikenav export-nir` (and its alias `spikenav export`); returns the exit code."""
    from spikenav._util.outpath import check_output
    from spikenav.formats.nir.exporter import export_nir, require_nir
    from spikenav.model import load

    nir = require_nir()  # fail early, with the install hint, when nir is missing
    output = check_output(args.output, inputs=[args.model], kind="file", option="-o")
    model = load(args.model)
    graph = export_nir(model, output, layers=args.layers, delay_resolution=args.delay_resolution, dt=args.dt)
    steps = graph.nodes["delays"].metadata["delay_steps"]
    out = {
        "path": str(args.output),
        "nir_version": getattr(nir, "version", None),
        "nodes": len(graph.nodes),
        "edges": len(graph.edges),
        "node_types": {name: type(node).__name__ for name, node in graph.nodes.items()},
        "neurons": int(graph.metadata["n_neurons"]),
        "synapses": int(graph.metadata["n_synapses"]),
        "layers": graph.metadata["layers"].split(","),
        "delay_resolution": int(graph.metadata["delay_resolution"]),
        "dt": float(graph.metadata["dt"]),
        "delay_steps_min": int(steps.min()),
        "delay_steps_max": int(steps.max()),
    }
    if args.json:
        print_json(out)
    else:
        print(
            f"wrote {out['path']}: {out['nodes']} NIR nodes, {out['edges']} NIR edges, {out['neurons']} neurons, "
            f"{out['synapses']} synapses (delays {out['delay_steps_min']}..{out['delay_steps_max']} steps x dt={out['dt']:g}; "
            f"layers {','.join(out['layers'])})"
        )
    return 0
