"""``spikenav report``: evaluate a finished training run and write the HTML report."""

from __future__ import annotations

import sys
from pathlib import Path

from ..cli import print_json


def register(sub) -> None:
    p = sub.add_parser("report", help="evaluate a training run and write the HTML report",
                       description="Run Tables I/II, adaptation and the learning curve on RUN; write DIR/index.html, "
                                   "figures and results.json.")
    p.add_argument("run", help="training run directory (from `spikenav train --out RUN`)")
    p.add_argument("-o", "--out", required=True, help="report directory")
    p.add_argument("--quick", action="store_true", help="fewer routes for Table I")
    p.add_argument("--json", action="store_true", help="print results.json's content")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..errors import SpikenavError
    from ..experiments.pipeline import report_run
    from .summary import print_summary

    out = Path(args.out)
    if out.exists() and not out.is_dir():  # say so before minutes of evaluation, not after
        raise SpikenavError(f"--out {out} exists and is not a directory")

    results = report_run(args.run, args.out, quick=args.quick,
                         log=(lambda s: None) if args.json else (lambda s: print(f"[spikenav] {s}", file=sys.stderr)))
    if args.json:
        print_json(results)
    else:
        print_summary(results)
        print(f"report: {results['report']}")
    return 0
