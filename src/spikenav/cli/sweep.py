"""``spikenav sweep SPEC.toml``: every cell of a parameter sweep, serial or on Dask."""

from __future__ import annotations

import sys

from spikenav._util.outpolicy import Declaration, Output, declare, new_or_marked
from spikenav.cli.main import int_in_range, print_json
from spikenav.cli.progress import progress_bar


def register(sub) -> None:
    """Add the `spikenav sweep` parser to `sub`."""
    p = sub.add_parser(
        "sweep",
        help="parameter sweep (train + experiments per cell), serial or on Dask",
        description="Run every cell of SPEC.toml (axes: seed, trials, tau, delta, delay_resolution, "
        "layers, planners, grid; experiments: table2, table1, adaptation). Cells stream "
        "into DIR/results.sqlite as they finish; DIR/report.html summarises them.",
    )
    p.add_argument("spec", help="sweep specification (TOML, a [sweep] table)")
    p.add_argument(
        "--scheduler",
        default="local",
        help="local (start a LocalCluster, default), serial (in-process, no Dask) or a scheduler address "
        "such as tcp://host:8786",
    )
    p.add_argument(
        "--workers", type=int_in_range(1, 1024), default=None, help="workers of a local cluster (default: one per core)"
    )
    p.add_argument("--out", default="sweep", help="sweep directory (default ./sweep)")
    p.add_argument("--resume", action="store_true", help="finish the sweep in --out: run only the missing cells")
    p.add_argument("--no-report", action="store_true", help="do not write DIR/report.html")
    p.add_argument("--json", action="store_true", help='print {"cells": [{"params", "results"}]} in SPEC order')
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Reads the SPEC; writes the sweep folder (resumable: kept on failure)."""
    return Declaration(
        [args.spec], [Output(args.out, "--out", kind="dir", owned=new_or_marked("results.sqlite"))], rollback=False
    )


def run(args) -> int:
    """Run `spikenav sweep`; returns the exit code."""
    from spikenav._util.outpath import check_output
    from spikenav.sweep import load_spec, run_sweep
    from spikenav.sweep.scheduler import check_scheduler

    check_output(args.out, inputs=[args.spec], kind="dir", option="--out")  # before the SPEC is even read
    check_scheduler(args.scheduler, args.workers)
    spec = load_spec(args.spec)
    total = spec.n_cells
    with progress_bar("sweep cells", total, enabled=not args.json) as update:
        outcome = run_sweep(
            spec,
            args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            on_cell=lambda done, n, cell: update(wall=f"{cell['wall_s']:.1f}s"),
        )
    report = None
    if not args.no_report and outcome.cells:
        from spikenav.report.sweep import build_sweep_report

        report = build_sweep_report(
            outcome.out,
            outcome.cells,
            list(spec.axes),
            settings={"spec": str(args.spec), "experiments": ", ".join(spec.experiments)},
        )
    if args.json:
        print_json(outcome.to_dict())
    else:
        print(
            f"{len(outcome.cells)}/{total} cells in {outcome.out / 'results.sqlite'}: {len(outcome.ran)} run now, "
            f"{outcome.skipped} already there; {outcome.wall_s:.1f} s ({args.scheduler})"
        )
        if report:
            print(f"report: {report}")
    if len(outcome.cells) < total:
        print(f"spikenav sweep: {total - len(outcome.cells)} cells missing; finish with --resume", file=sys.stderr)
        return 1
    return 0
