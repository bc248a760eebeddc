"""``spikenav export``: write a model's SWP network as a NIR file (see :mod:`spikenav.io.nir_export`)."""

from __future__ import annotations

from ..cli import print_json


def register(sub) -> None:
    p = sub.add_parser(
        "export", help="export a model's SWP network to NIR",
        description="Write the Spiking Wavefront Planner network of a model file as a NIR graph "
                    "(HDF5, readable with nir.read): IF neurons, one-hot Linear fan-out/fan-in and one "
                    "NIR Delay channel per synapse (delay = D * dt).")
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.nir", help="NIR file to write (replaced atomically)")
    p.add_argument("--layers", default=None, help="comma-separated cost layers (default current,obstacle,slope,blocked)")
    p.add_argument("--delay-resolution", type=int, default=1, metavar="K", help="SWP delays are round(K * cost)")
    p.add_argument("--dt", type=float, default=1.0, help="NIR time units per SWP step (default 1)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..io.nir_export import export_nir, require_nir
    from ..model import load

    nir = require_nir()  # fail early, with the install hint, when nir is missing
    model = load(args.model)
    graph = export_nir(model, args.output, layers=args.layers, delay_resolution=args.delay_resolution, dt=args.dt)
    steps = graph.nodes["delays"].metadata["delay_steps"]
    out = {
        "path": str(args.output),
        "nir_version": getattr(nir, "version", None),
        "nodes": len(graph.nodes),
        "edges": len(graph.edges),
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
        print(f"wrote {out['path']}: {out['nodes']} NIR nodes, {out['edges']} NIR edges, {out['neurons']} neurons, "
              f"{out['synapses']} synapses (delays {out['delay_steps_min']}..{out['delay_steps_max']} steps x dt={out['dt']:g}; "
              f"layers {','.join(out['layers'])})")
    return 0
