"""``spikenav learn-bag``: learn a model from recorded drives (ROS 1 and ROS 2 bags)."""

from __future__ import annotations

import sys
from pathlib import Path

from spikenav._util.outpolicy import Declaration, Output, declare, has_marker
from spikenav.cli.main import print_json, run_closing
from spikenav.cli.progress import progress_bar


def register(sub) -> None:
    """Add the `spikenav learn-bag` parser to `sub`."""
    p = sub.add_parser(
        "learn-bag",
        help="learn cost maps from recorded drives (ROS 1 .bag, ROS 2 SQLite or MCAP bags)",
        description="Split the recorded drives into waypoint legs, measure each with the shared robot pipeline, "
        "apply E-prop from --model and write the learned model and a per-leg table.",
    )
    p.add_argument("bags", nargs="+", metavar="BAG", help="bag files (.bag) or ROS 2 bag directories, in driving order")
    p.add_argument("--model", required=True, metavar="M", help="starting model (e.g. RUN/start_model.npz)")
    p.add_argument("-o", "--out", required=True, metavar="M2", help="learned model to write")
    p.add_argument("--topics", default=None, metavar="FILE.toml", help="topic mapping for bags recorded elsewhere")
    p.add_argument("--table", default=None, metavar="FILE", help="per-leg table, CSV or .json (default M2.legs.csv)")
    p.add_argument(
        "--calibration",
        default=None,
        metavar="FILE",
        help="sensor calibration: a run's config.json or a calibration JSON (default: the bag's, "
        "the model's, or fitted to the bag)",
    )
    p.add_argument("--mcap", default=None, metavar="FILE", help="write a Foxglove MCAP log of the learning")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Reads the bags (folders: every file), the model, --topics, --calibration; writes -o, the table, --mcap."""
    from spikenav.learning.bags import TABLE_FIELDS

    table = args.table or str(Path(args.out).with_name(Path(args.out).name.removesuffix(".npz") + ".legs.csv"))
    outputs = [
        Output(args.out, "-o"),
        Output(table, "--table", named=args.table is not None, owned=has_marker(TABLE_FIELDS[0].encode())),
    ]
    if args.mcap:
        outputs.append(Output(args.mcap, "--mcap"))
    return Declaration([*args.bags, args.model, args.topics, args.calibration], outputs)


def run(args) -> int:
    """Run `spikenav learn-bag`; returns the exit code."""
    from spikenav.learning.bags import learn_from_bags

    log = None
    if args.mcap and Path(args.mcap).exists():
        from spikenav.core.errors import SpikenavError

        raise SpikenavError(f"{args.mcap} exists; choose another --mcap")
    with progress_bar("learning", None, enabled=not args.json) as update:
        if args.mcap:
            from spikenav.formats.foxglove.sinks import BagLogSink

            log = BagLogSink(args.mcap)
        s = run_closing(
            log,
            lambda: learn_from_bags(
                args.bags,
                args.model,
                args.out,
                topics=args.topics,
                table=args.table,
                calibration=args.calibration,
                sink=log,
                on_trial=lambda n: update(trials=n),
            ),
        )
    if args.json:
        print_json(s.to_dict())
        return 0
    for note in s.notes:
        print(f"note: {note}", file=sys.stderr)
    speed = s.duration_s / s.wall_s if s.wall_s > 0 else float("inf")
    print(
        f"{len(s.bags)} bag(s), {s.duration_s:.0f} s of driving: {s.trials} trials, {s.legs} legs "
        f"({s.reached} reached, {s.timeouts} timeouts, {s.abandoned} abandoned) in {s.wall_s:.1f} s "
        f"({speed:.0f}x real time); calibration: {s.calibration}"
    )
    print(f"model: {s.model}\ntable: {s.table}")
    return 0
