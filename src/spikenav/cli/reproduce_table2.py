"""``spikenav reproduce table2``: Table II and Fig. 6, every pair of a learned network planned by each planner."""

from __future__ import annotations

import warnings

from spikenav.cli import reproduce_common as common
from spikenav.cli.main import add_delay_resolution, int_in_range, print_json


def add_parser(rs) -> None:
    """Add ``table2`` to the ``reproduce`` sub-commands ``rs``."""
    table2_authors = rs.add_parser(
        "table2",
        help="Table II: all pairs at grid distance >= 2 on a network",
        description="Table II and Fig. 6: every ordered pair at grid distance >= 2 planned by each planner.",
    )
    table2_authors.add_argument(
        "--network", metavar="PKL", help=f"network pickle, e.g. fixed_wgts.pkl ({common.DEFAULT_NOTE})"
    )
    table2_authors.add_argument(
        "--readout", default="legacy", choices=("legacy", "causal"), help="SWP readout (default legacy)"
    )
    add_delay_resolution(table2_authors)
    table2_authors.add_argument(
        "--rrt-seeds",
        type=int_in_range(1, 1000),
        default=3,
        metavar="N",
        help="seeds of the released RRT* (the paper's RRT* row: mean over seeds; default 3)",
    )
    common.add_outputs(table2_authors)
    table2_authors.set_defaults(func=run_table2)


def run_table2(args) -> int:
    """Run `spikenav reproduce table2`; returns the exit code."""
    common.check_outputs(args)
    from spikenav.paper import table2_authors

    args.network = common.located(args.network, "network", "--network")

    model = common.load_network(args.network)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = table2_authors.run_table2(
            model, readout=args.readout, delay_resolution=args.delay_resolution, rrt_seeds=args.rrt_seeds
        )
    common.warnings_to_stderr(caught, "table2")
    rows = table2_authors.rows_beside_paper(res)
    out = common.Outputs(
        args,
        "table2",
        "Table II: planners on every pair of the learned map",
        {
            "network": args.network,
            "readout": args.readout,
            "delay resolution": args.delay_resolution,
            "RRT* seeds": args.rrt_seeds,
        },
    )
    curves = None
    if out.wanted:
        from spikenav.paper.figures import fig3, fig3_paths, wave_gif
        from spikenav.report.figures import plot_cost_vs_distance

        if out.report is not None:
            out.report.add_table("Table II (ours beside the paper's)", rows)
        curves = table2_authors.fig6_curves(res)
        if curves:
            from spikenav.paper.published import LABELS

            out.figure(
                "fig6_cost_vs_distance.png",
                plot_cost_vs_distance(curves, "Fig. 6", labels=LABELS),
                "Fig. 6: mean normalized cost of the pairs whose minimum path length is at least x, per "
                "planner; bands are 99% confidence intervals.",
            )
        info = fig3_paths(model, readout=args.readout)
        out.figure("fig3_costmap.png", fig3(model, info), "Fig. 3: combined cost map and single-cost SWP paths.")
        out.gif("swp_wave.gif", lambda p: wave_gif(model, info["start"], info["goal"], p, args.readout))
    if args.json:
        out.finish()
        doc = {
            k: ({kk: vv for kk, vv in v.items() if kk != "per_pair"} if isinstance(v, dict) else v)
            for k, v in res.items()
        }
        if curves is not None:
            doc.setdefault("_meta", {})
            doc["_meta"] = {**doc["_meta"], "fig6": curves}
        print_json(doc)
        return 0
    print(f"Table II ({args.readout} readout, delay resolution {args.delay_resolution})")
    common.print_rows([{k: v for k, v in r.items()} for r in rows])
    rr = res.get("rrtstar")
    if rr and "per_seed" in rr:
        ps = rr["per_seed"]
        print(
            "RRT* row = the released RRT* (rrtstar_legacy), per seed: "
            + "; ".join(
                f"seed {s}: {L:.2f} m / {C:.2f} ({t:.1f} s)"
                for s, L, C, t in zip(rr["seeds"], ps["length_m"], ps["normalized_cost"], ps["seconds"])
            )
        )
    out.finish()
    return 0
