"""``spikenav report``: evaluate a finished training run, or summarise a sweep, as an HTML report."""

from __future__ import annotations

import sys
from pathlib import Path

from spikenav._util.outpolicy import Declaration, Output, declare, new_or_marked
from spikenav.cli.main import print_json
from spikenav.core.errors import SpikenavError


def register(sub) -> None:
    """Add the `spikenav report` parser to `sub`."""
    p = sub.add_parser(
        "report",
        help="evaluate a training run and write the HTML report",
        description="Run Tables I/II, adaptation and the learning curve on RUN; write DIR/index.html, "
        "figures and results.json. On a map (a Nav2 map YAML or a model file): the planners "
        "on its pairs and example routes drawn on the map image.",
    )
    p.add_argument(
        "run",
        help="training run directory (from `spikenav train --out RUN`), a sweep directory "
        "(from `spikenav sweep --out DIR`: the sweep summary across its axes), or a map: "
        "a Nav2 map YAML or a model file (.npz, e.g. from `spikenav import-map`)",
    )
    p.add_argument("-o", "--out", required=True, help="report directory")
    p.add_argument("--quick", action="store_true", help="fewer routes for Table I")
    p.add_argument("--json", action="store_true", help="print results.json's content")
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Reads the run, sweep or map (folders: every file); writes into the report folder."""
    return Declaration(
        [args.run],
        [
            Output(
                args.out,
                "-o",
                kind="dir",
                files=("index.html", "results.json"),
                owned=new_or_marked("index.html", "results.json", "report.html"),
            )
        ],
    )


def run(args) -> int:
    """Run `spikenav report`; returns the exit code."""
    from spikenav._util.outpath import check_output
    from spikenav.cli.summary import print_summary
    from spikenav.paper.pipeline import report_run

    # Say so before minutes of evaluation, not after: a file, a device, or the run itself.
    check_output(args.out, inputs=[args.run], kind="dir", option="-o")
    if is_sweep(Path(args.run)):
        return run_sweep_report(args)
    run = Path(args.run)
    if run.is_file() or (not run.is_dir() and run.suffix.lower() in (".yaml", ".yml", ".npz")):
        return run_map_report(args)  # a map: a missing one is named by its loader ("no map YAML at ...")

    results = report_run(
        args.run,
        args.out,
        quick=args.quick,
        log=(lambda s: None) if args.json else (lambda s: print(f"[spikenav] {s}", file=sys.stderr)),
    )
    if args.json:
        print_json(results)
    else:
        print_summary(results)
        print(f"report: {results['report']}")
    return 0


def run_map_report(args) -> int:
    """The report of a map (no training run): planners on its pairs, routes on the map image."""
    from spikenav.report.mapreport import build_map_report

    results = build_map_report(
        args.run,
        args.out,
        quick=args.quick,
        bar=not args.json,
        log=(lambda s: None) if args.json else (lambda s: print(f"[spikenav] {s}", file=sys.stderr)),
    )
    if args.json:
        print_json(results)
    else:
        for k, r in results["planners"].items():
            print(
                f"{k:18s} n={r.get('n')}  length {r.get('length_m', float('nan')):.2f} m  "
                f"normalized cost {r.get('normalized_cost', float('nan')):.2f}"
            )
        print(f"report: {results['report']}")
    return 0


def is_sweep(path: Path) -> bool:
    """Whether ``path`` is a sweep directory (it holds the sweep's spec and result store)."""
    from spikenav.sweep.runner import SPEC_FILE, STORE_FILE

    return (path / SPEC_FILE).is_file() and (path / STORE_FILE).is_file()


def run_sweep_report(args) -> int:
    """The sweep summary (each metric across each axis, 95% t intervals over seeds) into ``--out``."""
    from spikenav.report.sweep import build_sweep_report
    from spikenav.sweep.runner import SPEC_FILE, STORE_FILE
    from spikenav.sweep.spec import load_spec
    from spikenav.sweep.store import SweepStore

    sweep = Path(args.run)
    spec = load_spec(sweep / SPEC_FILE)
    with SweepStore(sweep / STORE_FILE, readonly=True) as store:
        cells = store.cells()
    if not cells:
        raise SpikenavError(f"{sweep} holds no finished cells yet; run `spikenav sweep ... --resume`")
    report = build_sweep_report(
        args.out, cells, list(spec.axes), settings={"sweep": str(sweep), "experiments": ", ".join(spec.experiments)}
    )
    total = spec.n_cells
    if args.json:
        print_json({"report": str(report), "cells": len(cells), "total": total})
    else:
        print(f"sweep {sweep}: {len(cells)}/{total} cells summarised")
        print(f"report: {report}")
    return 0
