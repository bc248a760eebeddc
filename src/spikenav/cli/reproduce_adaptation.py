"""``spikenav reproduce adaptation``: Fig. 5, re-planning on the networks before and after each update with an obstacle."""

from __future__ import annotations

from spikenav.cli import reproduce_common as common
from spikenav.cli.main import int_in_range, parse_cell, print_json


def add_parser(rs) -> None:
    """Add ``adaptation`` to the ``reproduce`` sub-commands ``rs``."""
    ad = rs.add_parser(
        "adaptation",
        help="Fig. 5: re-planning after updates with an obstacle",
        description="Fig. 5: the SWP route on the network before and after each update, and the "
        "per-edge changes of the combined map between consecutive networks.",
    )
    ad.add_argument("--before", metavar="PKL", help=f"network before the obstacle (chkpt.pkl; {common.DEFAULT_NOTE})")
    ad.add_argument(
        "--after",
        nargs="+",
        metavar="PKL",
        help=f"networks after each update, in order (adaptive/trial1.pkl trial2.pkl; {common.DEFAULT_NOTE})",
    )
    ad.add_argument("--start", type=parse_cell, default=(12, 11), help="start ROW,COL (default 12,11)")
    ad.add_argument("--goal", type=parse_cell, default=(5, 11), help="goal ROW,COL (default 5,11)")
    ad.add_argument("--readout", default="legacy", choices=("legacy", "causal"), help="SWP readout (default legacy)")
    ad.add_argument(
        "--top", type=int_in_range(1, 10**6), default=10, metavar="N", help="largest edge changes to list (default 10)"
    )
    common.add_outputs(ad)
    ad.set_defaults(func=run_adaptation)


def run_adaptation(args) -> int:
    """Run ``spikenav reproduce adaptation``: the table, ``--json``, and the figure and report when asked."""
    common.check_outputs(args)
    from spikenav.paper.adaptation_authors import adaptation

    args.before = common.located(args.before, "chkpt", "--before")
    args.after = args.after or [common.located(None, "adaptive", "--after", f"trial{k}.pkl") for k in (1, 2)]
    files = [args.before, *args.after]
    models = [common.load_network(f) for f in files]
    res = adaptation(files, args.start, args.goal, readout=args.readout, top=args.top, models=models)
    out = common.Outputs(
        args,
        "adaptation",
        "Fig. 5: adaptation to a placed obstacle",
        {"networks": ", ".join(map(str, files)), "start": args.start, "goal": args.goal, "readout": args.readout},
    )
    if out.wanted:
        if out.report is not None:
            _report_tables(out.report, res)
        _figure(out, models, res)
    if args.json:
        out.finish()
        print_json(res)
        return 0
    _print_adaptation(args, res)
    out.finish()
    return 0


def _report_tables(report, res: dict) -> None:
    """The planned paths and each update's largest edge changes, as tables of the HTML report."""
    report.add_table(
        "Planned paths",
        [
            {
                "network": n["file"],
                "path": " ".join(f"({r},{c})" for r, c in n["path"]),
                "normalized cost": n["normalized_cost"],
                "length (m)": n["length_m"],
            }
            for n in res["networks"]
        ],
    )
    for c in res["changes"]:
        report.add_table(
            f"Largest changes {c['from']} -> {c['to']}",
            [
                {
                    "edge": f"{tuple(x['edge'][0])}->{tuple(x['edge'][1])}",
                    "before": x["before"],
                    "after": x["after"],
                    "change": x["change"],
                    **x["layer_changes"],
                }
                for x in c["largest"]
            ]
            or [{"edge": "none"}],
        )


def _figure(out: common.Outputs, models: list, res: dict) -> None:
    """Fig. 5: the paths over the first network's cost map, and the per-edge changes of each update."""
    import numpy as np

    from spikenav.formats.authors.legacy import LEGACY_QUERY
    from spikenav.report.figures import plot_adaptation

    g = models[0].graph
    fig = plot_adaptation(
        g,
        models[0].costmap(list(LEGACY_QUERY)).values,
        [[tuple(p) for p in n["path"]] for n in res["networks"]],
        [np.asarray(c["delta"]) for c in res["changes"]],
        labels=[f"{k} update{'s' if k != 1 else ''} ({n['file']})" for k, n in enumerate(res["networks"])],
    )
    out.figure(
        "fig5_adaptation.png",
        fig,
        "Fig. 5: SWP paths after 0 (red), 1 (blue), 2 (green) updates over the "
        "first network's cost map (top); per-edge change of the combined map after each update (bottom).",
    )


def _print_adaptation(args, res: dict) -> None:
    """The route after each update and the largest edge changes, as text."""
    print(f"route {tuple(args.start)} -> {tuple(args.goal)} (SWP, {args.readout} readout)")
    for k, n in enumerate(res["networks"]):
        path = " ".join(f"({r},{c})" for r, c in n["path"])
        print(f"  after {k} update(s) [{n['file']}]: {path}  cost {n['normalized_cost']:.2f}, {n['length_m']:.2f} m")
    for c in res["changes"]:
        print(f"  {c['from']} -> {c['to']}: {c['n_changed']} edges changed, max |change| {c['max_abs_change']:.3f}")
        for x in c["largest"][: min(5, len(c["largest"]))]:
            lay = ", ".join(f"{k} {v:+.2f}" for k, v in x["layer_changes"].items() if v)
            print(f"    {tuple(x['edge'][0])}->{tuple(x['edge'][1])}: {x['before']:.2f} -> {x['after']:.2f} ({lay})")
    print(
        f"  paths differ: {'yes' if res['paths_differ'] else 'no'}; all distinct: {'yes' if res['all_distinct'] else 'no'}"
    )
