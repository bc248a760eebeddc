"""``spikenav bench``: the performance suite (see :mod:`spikenav.bench`)."""

from __future__ import annotations

import sys
from pathlib import Path

from spikenav._util.outpolicy import Declaration, Output, declare, has_marker
from spikenav.cli.main import UsageError, int_in_range, print_json


def register(sub) -> None:
    """Add the `spikenav bench` parser to `sub`."""
    p = sub.add_parser(
        "bench",
        help="run the performance benchmarks",
        description="Time the SWP against its peers (scipy, pyastar2d, scikit-image) in the same run.",
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="write the JSON report here, with its page (FILE with .html) and FILE_scaling.png beside it",
    )
    p.add_argument("--json", action="store_true", help="print the JSON report instead of the table")
    p.add_argument("--quick", action="store_true", help="tiny sizes and few repeats (smoke test)")
    p.add_argument("--cases", default=None, help="comma-separated case names, e.g. park-query,big-wave")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=0, help="seed of the generated problems")
    p.add_argument(
        "--model",
        default=None,
        metavar="MAP.yaml|M.npz",
        help="also time Model.plan on your own map (a Nav2 map YAML or a model file) against igraph, "
        "scipy and pyastar2d; alone, only that case runs",
    )
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Reads --model (and a map YAML's image); writes --out, FILE.html and FILE_scaling.png beside it."""
    from spikenav.cli.import_map import map_files

    inputs = map_files(args.model) if args.model and str(args.model).endswith((".yaml", ".yml")) else [args.model]
    if not args.out:
        return Declaration(inputs, [])
    out = Path(args.out)  # the page and the figure as spikenav.bench writes them
    return Declaration(
        inputs,
        [
            Output(out, "--out"),
            Output(
                out.with_suffix(".html"), "--out (its page)", named=False, owned=has_marker(b"spikenav bench", 1 << 16)
            ),
            Output(
                out.parent / f"{out.stem}_scaling.png",
                "--out (its figure)",
                named=False,
                owned=has_marker(b"matplotlib"),
            ),
        ],
    )


def run(args) -> int:
    """Run `spikenav bench`; returns the exit code."""
    from spikenav.bench.runner import print_table, run_suite, select

    try:
        names = select(args.cases) if args.cases or not args.model else []
    except KeyError as exc:
        raise UsageError(exc.args[0]) from None
    user_map = None
    if args.model:  # loaded now: a bad map is refused in one line, not reported as a failed case
        from spikenav.bench.cases_user import USER_CASE_NAME
        from spikenav.bench.timing import timed
        from spikenav.model import load_map

        model, load_s = timed(lambda: load_map(args.model))
        user_map = (args.model, model, load_s)
        names = [n for n in names if n != USER_CASE_NAME] + [USER_CASE_NAME]
    progress = None if args.json else (lambda name: print(f"running {name} ...", file=sys.stderr, flush=True))
    report = run_suite(names, quick=args.quick, out=args.out, progress=progress, seed=args.seed, user_map=user_map)
    if args.json:
        print_json(report)
    else:
        print_table(report)
        if args.out:
            print(f"wrote {args.out}")
    return 0
