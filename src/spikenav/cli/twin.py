"""``spikenav twin RUN``: a run learned in the Aldrich Park twin beside the paper, on the same scale.

Prints (or ``--json``) the Pearson r of each learned layer against the authors' learned map
over the edges both drove, Table II with the paper's settings (``evaluate --readout legacy
--planners swp,astar_legacy,naive``) and Table I in simulation on the paper's 25 routes, each
next to the published value and its relative difference. ``--info`` prints the twin itself
(counts and fit figures) without a run. ``--schedule`` prints how closely a twin with ideal
readings learns the authors' layers on its own trial schedules, per E-prop rule (no run needed).
"""

from __future__ import annotations

from spikenav.cli.main import print_json


def register(sub) -> None:
    """Add the `spikenav twin` parser to `sub`."""
    p = sub.add_parser(
        "twin",
        help="a run in the Aldrich Park twin beside the paper (layers, Tables I and II)",
        description="Compare a run trained with --world aldrich to the authors' learned map and the "
        "paper's Tables I and II, on the same scale.",
    )
    p.add_argument("run", nargs="?", help="finished training run directory (spikenav train --world aldrich)")
    p.add_argument("--info", action="store_true", help="describe the twin (counts, fit figures) and stop")
    p.add_argument(
        "--schedule",
        action="store_true",
        help="the r a twin with ideal readings reaches on its own trial schedules, per E-prop rule; stop",
    )
    p.add_argument("--no-table1", action="store_true", help="skip Table I (driving the 25 routes takes longest)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run `spikenav twin`; returns the exit code."""
    from spikenav.runs.folder import RunError
    from spikenav.worlds.aldrich.build import load_twin

    if args.info:
        info = load_twin().summary()
        if args.json:
            print_json(info)
        else:
            for k, v in info.items():
                print(f"{k}: {v}")
        return 0
    if args.schedule:
        return _run_schedule(args)
    if not args.run:
        raise RunError("give a run directory (spikenav train --world aldrich --out RUN) or --info")
    from spikenav.paper.twin_check import compare_run

    result = compare_run(args.run, table1=not args.no_table1)
    if args.json:
        print_json(result)
        return 0
    _print_comparison(result)
    return 0


def _run_schedule(args) -> int:
    """``--schedule``: the r a twin with ideal readings reaches on its own schedules, per E-prop rule."""
    from spikenav.model import import_legacy
    from spikenav.paper.twin_check import schedule_estimate
    from spikenav.worlds.aldrich.twin import network_path

    real = import_legacy(network_path())
    out = {
        f"{tr}/{lg}": schedule_estimate(real, tr, lg)
        for tr, lg in (("text", "own"), ("released", "own"), ("released", "previous"))
    }
    if args.json:
        print_json(out)
    else:
        for rule, layers in out.items():
            print(
                f"{rule}: "
                + ", ".join(
                    f"{k} r {v['node_r']:.2f} (node-constant), {v['free_r']:.2f} "
                    f"(free per leg; {v['fit_r']:.2f} on its own schedules)"
                    for k, v in layers.items()
                )
            )
    return 0


def _print_comparison(result: dict) -> None:
    """The run's learned layers and tables beside the authors' map and the paper, as rich tables."""
    from rich.table import Table

    from spikenav.cli.summary import console

    con = console()
    t = Table(title=f"Learned layers vs the authors' map ({result['layers']['edges_both']} edges both drove)")
    for h in ("layer", "Pearson r", "ceiling (one value per waypoint)"):
        t.add_column(h, justify="right")
    for k in ("current", "obstacle", "slope"):
        t.add_row(k, f"{result['layers'][k]['r']:.3f}", f"{result['layers'][k].get('ceiling_r', float('nan')):.3f}")
    con.print(t)
    t = Table(title="Twin beside the paper (difference in %)")
    for h in ("table", "planner", "metric", "twin", "paper", "diff %"):
        t.add_column(h, justify="right")
    for row in result["rows"]:
        d = row["diff_pct"]
        t.add_row(
            row["table"],
            row["planner"],
            row["metric"],
            f"{row['twin']:.2f}",
            f"{row['paper']:.2f}",
            "-" if d is None else f"{d:+.1f}",
        )
    con.print(t)
    t = Table(title="Table II after the fill-in (as the paper's map), the map as learned beside")
    for h in ("planner", "metric", "filled in", "as learned", "paper", "diff % (filled in)"):
        t.add_column(h, justify="right")
    for row in result.get("table2_filled_in", []):
        d = row["diff_pct"]
        t.add_row(
            row["planner"],
            row["metric"],
            f"{row['filled_in']:.2f}",
            f"{row['learned']:.2f}",
            f"{row['paper']:.2f}",
            "-" if d is None else f"{d:+.1f}",
        )
    con.print(t)
