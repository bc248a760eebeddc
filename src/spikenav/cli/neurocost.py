"""``spikenav neurocost``: mean SWP spikes and synaptic events per plan vs A*'s edge relaxations."""

from __future__ import annotations

from spikenav.cli.main import int_in_range, print_json
from spikenav.cli.progress import progress_bar


def register(sub) -> None:
    """Add the `spikenav neurocost` parser to `sub`."""
    p = sub.add_parser(
        "neurocost",
        help="spikes and synaptic events per SWP plan vs A* edge relaxations",
        description="Plan every ordered pair of waypoints with the SWP and with A* on the same cost map; print the "
        "mean spikes emitted and synaptic events delivered per SWP plan (the cost on a neuromorphic "
        "chip) next to A*'s mean edge relaxations. Definitions: spikenav.swp.neurocost.",
    )
    p.add_argument(
        "--model",
        required=True,
        help="model file (.npz), or an authors' network pickle (.pkl, read with the restricted loader)",
    )
    p.add_argument(
        "--layers", default=None, help="comma-separated cost layers (default current,obstacle,slope,blocked)"
    )
    p.add_argument(
        "--min-grid-distance",
        type=int_in_range(1, 10**6),
        default=1,
        metavar="K",
        help="only pairs at least K cells apart (Chebyshev; Table II uses 2; default 1 = all pairs)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run `spikenav neurocost`; returns the exit code."""
    from spikenav.model import import_legacy, load
    from spikenav.paper.neurocost import survey

    model = import_legacy(args.model) if str(args.model).endswith(".pkl") else load(args.model)
    with progress_bar("neurocost", model.graph.n_nodes, enabled=not args.json) as update:
        res = survey(model, args.layers, args.min_grid_distance, progress=update)
    out = res.to_dict()
    if args.json:
        print_json(out)
    else:
        print(
            f"{res.pairs} ordered pairs ({res.unreachable} unreachable skipped) on {res.neurons} neurons / "
            f"{res.synapses} synapses, layers {','.join(res.layers)}"
        )
        print(
            f"SWP per plan: {res.swp_spikes_mean:.1f} spikes, {res.swp_synaptic_events_mean:.1f} synaptic events, "
            f"{res.swp_steps_mean:.1f} time steps"
        )
        print(
            f"A*  per plan: {res.astar_edge_relaxations_mean:.1f} edge relaxations, "
            f"{res.astar_expansions_mean:.1f} node expansions"
        )
    return 0
