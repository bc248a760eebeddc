"""``spikenav demo``: the main job (``make demo``): learn, evaluate, report."""

from __future__ import annotations

import sys

from ..cli import int_in_range, print_json
from ..limits import MAX_TRIALS
from .progress import progress_bar


def register(sub) -> None:
    p = sub.add_parser("demo", help="learn the park, run every experiment, write the report",
                       description="Train 350 trials in the simulated park, run Tables I/II, adaptation and the learning "
                                   "curve, write an HTML report and results.json, print a summary.")
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo); an existing run is resumed")
    p.add_argument("--quick", action="store_true", help="a handful of trials and routes (for tests)")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=0, help="seed of the whole run")
    p.add_argument("--trials", type=int_in_range(1, MAX_TRIALS), default=None, help="override the number of trials")
    p.add_argument("--world", default="park",
                   help="world to learn and run the experiments in: park (default, the fast kinematic one), mujoco "
                        "(the Jackal on MuJoCo; pip install spikenav[mujoco]), aldrich, mujoco-aldrich")
    p.add_argument("--json", action="store_true", help="print results.json's content instead of the summary")
    p.set_defaults(func=run)


def _log(msg: str) -> None:
    print(f"[spikenav] {msg}", file=sys.stderr, flush=True)


def run(args) -> int:
    from ..experiments.pipeline import run_demo
    from .summary import print_summary

    from ..world import WORLDS, WorldConfigError

    if args.world not in WORLDS:
        raise WorldConfigError(f"unknown world {args.world!r}; known: {', '.join(sorted(WORLDS))}")
    n = args.trials if args.trials is not None else (8 if args.quick else 350)
    with progress_bar("training", n, enabled=not args.json) as update:
        results = run_demo(args.out, quick=args.quick, seed=args.seed, trials=args.trials, world=args.world,
                           log=_log if not args.json else (lambda s: None),
                           on_trial=lambda o, timeouts: update(trial=o.trial, timeouts=timeouts, mse_truth=f"{o.mse_truth:.3f}"))
    if args.json:
        print_json(results)
        return 0
    print_summary(results)
    print(f"report: {results['report']}")
    return 0
