"""``spikenav reproduce {table1,table2,learning,adaptation}``: the paper's results from the
authors' released data (see :mod:`spikenav.paper`).

Every sub-command prints a table beside the published numbers, ``--json`` prints every number,
``--figures DIR`` writes the figures as PNG (and GIF) files and ``--report DIR`` writes one
self-contained HTML report ``DIR/<sub-command>.html``. Skipped inputs are reported as one
``warning:`` line each on stderr, naming the file.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from typing import Any

from spikenav.cli.main import print_json, sub_commands
from spikenav.cli.reproduce_adaptation import add_parser as add_adaptation
from spikenav.cli.reproduce_common import (
    DEFAULT_NOTE,
    Outputs,
    add_outputs,
    check_outputs,
    load_network,
    located,
    print_rows,
    warnings_to_stderr,
)
from spikenav.cli.reproduce_table2 import add_parser as add_table2
from spikenav.cli.reproduce_training import add_parser as add_training
from spikenav.paper.table1_authors import T1_COLUMNS, T1_LABELS


def register(sub) -> None:
    """Add the `spikenav reproduce` parser and its sub-commands to `sub`."""
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's tables and figures from the released data",
        description="Reproduce Tables I/II and Figs. 3-6 of Espino, Bain, Krichmar 2024 "
        "from the authors' released robot data.",
    )
    rs = sub_commands(p)
    _add_table1(rs)
    add_table2(rs)
    _add_learning(rs)
    add_training(rs, DEFAULT_NOTE, located)
    add_adaptation(rs)


def _add_table1(rs) -> None:
    t1 = rs.add_parser(
        "table1",
        help="Table I from real route logs (RRT* / A* / SWP)",
        description="Table I: per planner, mean path length, normalized cost, the paper's "
        "'current drawn', mean current, charge, obstacles and slope over the routes "
        "driven by all three planners; t-tests SWP vs each (Bonferroni). By default the "
        "released analysis: start record kept, scipy.stats.ttest_ind two-sided, "
        "Bonferroni over the 2 comparisons; the alternatives are shown where they differ.",
    )
    t1.add_argument("--network", metavar="PKL", help=f"network pickle, e.g. fixed_wgts.pkl ({DEFAULT_NOTE})")
    t1.add_argument("--routes", metavar="DIR", help=f"folder of route logs PLANNER_R-C_R-C.txt ({DEFAULT_NOTE})")
    start = t1.add_mutually_exclusive_group()
    start.add_argument(
        "--include-start-record",
        dest="include_start_record",
        action="store_true",
        default=True,
        help="count each log's first record (the start waypoint itself), as the released analysis did (the default)",
    )
    start.add_argument(
        "--exclude-start-record",
        dest="include_start_record",
        action="store_false",
        help="drop each log's first record (the approach drive to the start)",
    )
    t1.add_argument(
        "--test",
        choices=("released", "paired"),
        default="released",
        help="released: scipy.stats.ttest_ind as the released analysis (default); paired: ttest_rel "
        "over the same routes. Both two-sided, Bonferroni x2",
    )
    add_outputs(t1)
    t1.set_defaults(func=run_table1)


def _add_learning(rs) -> None:
    le = rs.add_parser(
        "learning",
        help="Fig. 4: learning curve from per-trial pickles wp_N.pkl",
        description="Fig. 4: MSE of each trial's combined map (layers 0,1,4,5) against the last trial's.",
    )
    le.add_argument("--checkpoints", metavar="DIR", help=f"folder of wp_N.pkl network pickles ({DEFAULT_NOTE})")
    le.add_argument("--rounded", action="store_true", help="compare the integer delays round(w), not the float map")
    add_outputs(le)
    le.set_defaults(func=run_learning)


# ---------------------------------------------------------------------- table1


def table1_rows(t: dict) -> list[dict]:
    """The rows of the Table I printout: one per measure, each planner's value beside the paper's.

    Parameters
    ----------
    t : dict
        The result of :func:`spikenav.paper.table1_authors.reproduce_table1`.

    Returns
    -------
    list of dict
        ``{"measure": label, PLANNER: value, "PLANNER paper": value, "p PLANNER": p}`` per
        measure (no p-value for the SWP, the reference).
    """
    from spikenav.paper import published as paper

    rows = []
    for m, label in T1_COLUMNS:
        row: dict[str, Any] = {"measure": label}
        for k in ("rrtstar", "astar", "swp"):
            name = T1_LABELS[k]
            row[name] = t[k][m]
            row[f"{name} paper"] = paper.TABLE1[k].get(m)
            if k != "swp":
                row[f"p {name}"] = t[k]["p_values"][m]
        rows.append(row)
    return rows


def run_table1(args) -> int:
    """Run `spikenav reproduce table1`; returns the exit code."""
    check_outputs(args)
    from spikenav.paper.figures import fig3, fig3_paths, wave_gif
    from spikenav.paper.table1_authors import reproduce_table1

    args.network = located(args.network, "network", "--network")
    args.routes = located(args.routes, "routes", "--routes")

    model = load_network(args.network)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t = reproduce_table1(model, args.routes, include_start=args.include_start_record, test=args.test)
    warnings_to_stderr(caught, "table1")
    ignored = t["_meta"].get("ignored_dirs") or []
    if ignored:
        print(
            f"spikenav reproduce table1: note: ignored {len(ignored)} subfolder(s) of {args.routes}, which are not "
            f"routes: {', '.join(d + '/' for d in ignored)}",
            file=sys.stderr,
        )
    t["_meta"]["settings"].update({"network": str(args.network), "routes_dir": str(args.routes)})
    out = Outputs(
        args,
        "table1",
        "Table I: planners on routes driven by the robot",
        {
            "network": args.network,
            "routes": args.routes,
            "routes used": t["swp"]["n"],
            "skipped logs": len(t["_meta"]["skipped"]),
            "include start record": args.include_start_record,
            "layers": ", ".join(t["_meta"]["settings"]["layers"]),
            "test": t["_meta"]["settings"]["test"],
        },
    )
    if out.wanted:
        _table1_figures(model, t, out, fig3, fig3_paths, wave_gif)
    if args.json:
        out.finish()
        print_json(t)
        return 0
    n = t["swp"]["n"]
    print(
        f"Table I: {n} route{'s' if n != 1 else ''} driven by RRT*, A* and SWP "
        f"(paper: 25); {len(t['_meta']['skipped'])} log(s) skipped"
    )
    print_rows(table1_rows(t))
    rep = t["_meta"]["repeats"]
    print(
        f"{rep['n_routes_with_repeats']} route(s) had repeated drives ({rep['n_logs_with_repeats']} log(s)); "
        "the table uses each route's first drive."
    )
    if rep["n_logs_with_repeats"]:
        print("Later drives (separately):")
        print_rows(
            [
                {
                    "measure": label,
                    **{
                        f"{T1_LABELS[k]} (n={rep['later_drives'][k]['n_drives']})": rep["later_drives"][k][m]
                        for k in ("rrtstar", "astar", "swp")
                    },
                }
                for m, label in T1_COLUMNS
            ]
        )
    if n < 2:
        print("p-values need at least two routes per planner (shown as -).")
    _print_table1_marks(t)
    out.finish()
    return 0


def _print_table1_marks(t: dict) -> None:
    """The significance marks beside the paper's, and each named alternative where it differs."""
    from spikenav.paper import published as paper
    from spikenav.paper.table1_authors import PAPER_COLUMNS

    for k in ("rrtstar", "astar"):
        ours = [m for m in t[k]["significant"] if m in PAPER_COLUMNS]
        print(
            f"significant vs SWP, {T1_LABELS[k]}: {', '.join(ours) or 'none'} "
            f"(paper: {', '.join(paper.TABLE1[k]['significant']) or 'none'})"
        )
    for name, v in t["_meta"].get("variants", {}).items():
        if not v["differs"]:
            print(f"with {name}: the same to 2 decimals")
            continue
        cells = [
            f"{T1_LABELS[d['planner']]} {d['column']} "
            + (
                f"{', '.join(d['variant']) or 'none'} (not {', '.join(d['this']) or 'none'})"
                if d["column"] == "significant"
                else f"{d['variant']:.2f} (not {d['this']:.2f})"
            )
            for d in v["differs"]
        ]
        print(f"with {name}: " + "; ".join(cells))


def _table1_figures(model, t, out, fig3, fig3_paths, wave_gif) -> None:
    from spikenav.formats.authors.legacy import LEGACY_QUERY
    from spikenav.report.figures import PLANNER_COLORS, plot_costmap

    info = fig3_paths(model)
    t["_meta"]["fig3"] = info
    if out.report is not None:
        out.report.add_table("Table I (ours beside the paper's)", table1_rows(t))
        out.report.add_table("Skipped route logs", t["_meta"]["skipped"] or [{"file": "none", "reason": ""}])
    out.figure(
        "fig3_costmap.png",
        fig3(model, info),
        "Fig. 3: combined cost map (layers current, obstacle, slope, "
        "blocked); nodes coloured by mean incoming cost; SWP paths minimising current (green), obstacle (red), "
        f"slope (blue) from {tuple(info['start'])} to {tuple(info['goal'])}.",
    )
    values = model.costmap(list(LEGACY_QUERY)).values
    for r in t["_meta"]["routes"][:8]:
        paths = []
        for key, label in (("rrtstar", "RRT*"), ("astar", "A*"), ("swp", "SWP")):
            from spikenav.formats.authors.routes import read_route_log

            log = read_route_log(Path(out.args.routes) / r["files"][key])
            paths.append((label, log.waypoints, PLANNER_COLORS[key]))
        s, g = tuple(r["start"]), tuple(r["goal"])
        out.figure(
            f"table1_route_{s[0]}-{s[1]}_{g[0]}-{g[1]}.png",
            plot_costmap(model.graph, values, paths, f"driven routes {s} -> {g}"),
            f"Routes driven from {s} to {g} by RRT*, A* and the SWP.",
        )
    out.gif("swp_wave.gif", lambda p: wave_gif(model, info["start"], info["goal"], p))


# ---------------------------------------------------------------------- learning
def run_learning(args) -> int:
    """Run `spikenav reproduce learning`; returns the exit code."""
    check_outputs(args)
    from spikenav.paper.learning_authors import learning_curve

    args.checkpoints = located(args.checkpoints, "checkpoints", "--checkpoints")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = learning_curve(args.checkpoints, rounded=args.rounded)
    warnings_to_stderr(caught, "learning")
    out = Outputs(
        args,
        "learning",
        "Fig. 4: learning curve",
        {"checkpoints": args.checkpoints, "reference": res["reference"], "layers": ", ".join(res["layers"])},
    )
    if out.wanted:
        from spikenav.report.figures import plot_learning_curve

        if out.report is not None:
            out.report.add_table(
                "MSE per trial", [{"trial": n, "mse": m} for n, m in zip(res["trials"], res["mse"])], digits=5
            )
        out.figure(
            "fig4_learning_curve.png",
            plot_learning_curve(res["trials"], res["mse"], "Fig. 4"),
            f"Fig. 4: MSE of each trial's combined delays against {res['reference']}.",
        )
    if args.json:
        out.finish()
        print_json(res)
        return 0
    print(f"learning curve: {len(res['trials'])} trials, reference {res['reference']}")
    for n, m in zip(res["trials"], res["mse"]):
        print(f"  trial {n:5d}  mse {m:.5f}")
    out.finish()
    return 0
