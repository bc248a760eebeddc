"""``spikenav demo``: the main job (``make demo``): learn, evaluate, report."""

from __future__ import annotations

import sys

from spikenav._util.outpolicy import Declaration, Output, declare, new_or_marked
from spikenav.cli.main import int_in_range, print_json
from spikenav.cli.progress import progress_bar
from spikenav.core.limits import MAX_TRIALS, argparse_float


def register(sub) -> None:
    """Add the `spikenav demo` parser to `sub`."""
    p = sub.add_parser(
        "demo",
        help="learn the park, run every experiment, write the report",
        description="Train 350 trials in the simulated park, run Tables I/II, adaptation and the learning "
        "curve, write an HTML report and results.json, print a summary.",
    )
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo); an existing run is resumed")
    p.add_argument("--quick", action="store_true", help="a handful of trials and routes (for tests)")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=0, help="seed of the whole run")
    p.add_argument("--trials", type=int_in_range(1, MAX_TRIALS), default=None, help="override the number of trials")
    p.add_argument(
        "--world",
        default="park",
        help="world to learn and run the experiments in: park (default, the fast kinematic one), mujoco "
        "(the Jackal on MuJoCo; pip install spikenav[mujoco]), aldrich, mujoco-aldrich",
    )
    p.add_argument("--json", action="store_true", help="print results.json's content instead of the summary")
    p.add_argument(
        "--no-fetch",
        action="store_true",
        help="do not download the authors' data when it is missing (--quick never downloads)",
    )
    p.add_argument(
        "--fetch-timeout",
        type=argparse_float(0.001, 3600.0),
        default=5.0,
        metavar="S",
        help="seconds to wait for the data server before going on without it (default 5)",
    )
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Writes the demo folder (its run is resumable: kept on failure)."""
    return Declaration([], [Output(args.out, "--out", kind="dir", owned=_ours)], rollback=False)


def _ours(folder) -> bool:
    """The demo's own folder: new, empty, a finished demo, or one holding a demo's run (resumed)."""
    from pathlib import Path

    return new_or_marked("index.html", "results.json")(folder) or any(
        (run / "config.json").exists() for run in Path(folder).glob("run_*")
    )


def _log(msg: str) -> None:
    print(f"[spikenav] {msg}", file=sys.stderr, flush=True)


def fetch_if_missing(timeout: float, quiet: bool = False, base_url: str | None = None) -> str | None:
    """Download the authors' data when some of it is missing; returns a one-line note of what is
    left out, or None when everything is there. Gives up after ``timeout`` s without a server.
    """
    from spikenav.formats.authors.data import DataError, DataUnreachableError, fetch, missing

    todo = missing()
    if not todo:
        return None
    with progress_bar("fetching the authors' data (bytes)", sum(e.size for e in todo), enabled=not quiet) as update:
        try:
            fetch(base_url=base_url, timeout=timeout, advance=lambda n: update(advance=n))
        except DataUnreachableError:
            return (
                "the authors' data could not be fetched (no network?): left out the reproduction from the complete "
                "release (75 route logs, 350 checkpoints); run `spikenav data fetch` later"
            )
        except DataError as exc:
            return f"the authors' data could not be fetched ({exc}): left out the complete release; retry `spikenav data fetch`"
    return None


def run(args) -> int:
    """Run `spikenav demo`; returns the exit code."""
    from spikenav._util.outpath import check_output
    from spikenav.cli.summary import print_summary
    from spikenav.paper.pipeline import run_demo

    check_output(args.out, kind="dir", option="--out")
    if not (args.quick or args.no_fetch):
        note = fetch_if_missing(args.fetch_timeout, quiet=args.json)
        if note:
            from spikenav.formats.authors.data import locate

            shared = locate("network")
            extra = f"; reproducing from the {shared.source} part only ({shared.path.parent})" if shared else ""
            _log(note + extra)
    from spikenav.worlds import WORLDS, WorldConfigError

    if args.world not in WORLDS:
        raise WorldConfigError(f"unknown world {args.world!r}; known: {', '.join(sorted(WORLDS))}")
    n = args.trials if args.trials is not None else (8 if args.quick else 350)
    with progress_bar("training", n, enabled=not args.json) as update:
        results = run_demo(
            args.out,
            quick=args.quick,
            seed=args.seed,
            trials=args.trials,
            world=args.world,
            log=_log if not args.json else (lambda s: None),
            on_trial=lambda o, timeouts: update(trial=o.trial, timeouts=timeouts, mse_truth=f"{o.mse_truth:.3f}"),
        )
    if args.json:
        print_json(results)
        return 0
    print_summary(results)
    print(f"report: {results['report']}")
    return 0
