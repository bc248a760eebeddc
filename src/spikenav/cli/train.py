"""``spikenav train``: the paper's learning loop in the simulated park."""

from __future__ import annotations

import sys

from spikenav._util.outpolicy import Declaration, Output, declare, new_or_marked
from spikenav.cli.main import int_in_range, print_json, run_closing
from spikenav.cli.progress import progress_bar
from spikenav.cli.train_schedule import add_arguments as add_schedule_arguments
from spikenav.cli.train_schedule import run_schedule
from spikenav.core.limits import MAX_TRIALS
from spikenav.learning.explore import EXPLORATIONS
from spikenav.learning.rules import RULES


def register(sub) -> None:
    """Add the `spikenav train` parser to `sub`."""
    p = sub.add_parser(
        "train",
        help="learn cost maps in the simulated park",
        description="Run the learning loop (Levy goal, SWP plan, drive, measure, E-prop) for N trials.",
    )
    p.add_argument("--world", default="park", help="world name (default park)")
    p.add_argument("--trials", type=int_in_range(1, MAX_TRIALS), default=None, help="number of trials (default 350)")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=None, help="seed of the whole run (default 0)")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument(
        "--faults",
        default=None,
        metavar="SPEC",
        help="inject sensor faults: a preset (none, mild, harsh), all=RATE, and/or KIND=RATE items, "
        "comma-separated, e.g. gps_dropout=0.1,imu_spike=0.05; kinds: gps_dropout, gps_jump, "
        "imu_spike, lidar_missing, lidar_zero, current_spike (rates per reading); magnitudes "
        "gps_jump_m, imu_spike_rad, current_spike_A",
    )
    p.add_argument(
        "--eprop-rule",
        choices=tuple(RULES),
        default=None,
        help="the E-prop rule: 'driven' (only the driven edges, each with its source waypoint's trace: "
        "the authors' 350 training trials, which gave the paper's results; default), 'incoming' "
        "(every delay into the entered waypoint with its source's trace: the authors' later code, "
        "their adaptive trials) or 'text' (every delay into it by the same amount)",
    )
    p.add_argument(
        "--eprop-trace",
        choices=("text", "released"),
        default=None,
        help="deprecated: --eprop-rule text / incoming ('released' was the later rule, now 'incoming')",
    )
    p.add_argument(
        "--exploration",
        choices=EXPLORATIONS,
        default=None,
        help="goal selection: 'released' (per-coordinate Levy steps, any waypoint at Euclidean grid "
        "distance > 1, as the authors' robot; default) or 'isotropic' (a Levy jump in a random "
        "direction, Chebyshev distance >= 2)",
    )
    p.add_argument(
        "--eprop-legs",
        choices=("own", "previous"),
        default=None,
        help="which leg's costs a waypoint learns: 'own' (the leg into it; default) or 'previous' (the "
        "leg before it, as the authors' released networks show)",
    )
    add_schedule_arguments(p)
    p.add_argument(
        "--bag",
        default=None,
        metavar="PATH",
        help="record the robot's messages as a bag (PATH.bag: ROS 1; else a ROS 2 bag directory); "
        "RUN/start_model.npz is the model it started from (for learn-bag)",
    )
    p.add_argument(
        "--bag-format",
        choices=("ros1", "sqlite3", "mcap"),
        default=None,
        help="bag format (default: ros1 for *.bag, else sqlite3)",
    )
    p.add_argument("--mcap", default=None, metavar="FILE", help="write a Foxglove MCAP log of the run")
    p.add_argument("--live", action="store_true", help="serve the run live to Foxglove (WebSocket on 127.0.0.1)")
    p.add_argument("--port", type=int_in_range(0, 65535), default=8765, help="WebSocket port for --live (default 8765)")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=run)
    declare(p, declared)


#: Files a run writes in its folder (spikenav.learning.agent); checked against --bag and --mcap.
RUN_OUTPUTS = ("config.json", "truth.npz", "model.npz", "trials.sqlite", "start_model.npz")


def declared(args) -> Declaration:
    """Writes the run folder (a folder of ours: new, empty, holding a run, or the ``.lock`` of a run
    killed while it was being set up), --bag and --mcap.

    A run is resumable, so a failed train keeps what it established (spikenav.runs.folder).
    """
    outputs = [Output(args.out, "--out", kind="dir", files=RUN_OUTPUTS, owned=new_or_marked("config.json", ".lock"))]
    if args.bag:
        ros1 = (args.bag_format or ("ros1" if str(args.bag).endswith(".bag") else "sqlite3")) == "ros1"
        outputs.append(Output(args.bag, "--bag", kind="file" if ros1 else "dir"))
    if args.mcap:
        outputs.append(Output(args.mcap, "--mcap"))
    return Declaration([], outputs, rollback=False)


def run(args) -> int:
    """Run `spikenav train`; returns the exit code."""
    from spikenav.learning.agent import TrainConfig, train
    from spikenav.worlds.park.faults import SensorFaults

    config = TrainConfig(world=args.world)
    eprop_rule = _eprop_rule(args)
    if args.schedule is not None:
        return run_schedule(args, eprop_rule or "driven")
    _set_rule(args, config, eprop_rule)
    faults = SensorFaults.parse(args.faults) if args.faults is not None else None  # bad specs fail before any work
    total = args.trials if args.trials is not None else config.trials
    record = _recording(args)

    def training():
        with progress_bar("training", total, enabled=not args.json) as update:
            return train(
                args.out,
                config,
                resume=args.resume,
                trials=args.trials,
                seed=args.seed,
                faults=faults,
                on_trial=lambda o, timeouts: update(trial=o.trial, timeouts=timeouts, mse_truth=f"{o.mse_truth:.3f}"),
                record=record,
            )

    summary = run_closing(record, training)
    out = summary.to_dict()
    if record is not None:
        out["recording"] = {
            "bag": record.bag_info or None,
            "mcap": str(record.mcap) if record.mcap else None,
            "start_model": str(record.start_model) if record.start_model else None,
        }
    if args.json:
        print_json(out)
    else:
        _print_summary(summary, record)
    return 0


def _eprop_rule(args) -> str | None:
    """``--eprop-rule``, or the deprecated ``--eprop-trace``'s name for it (with a warning)."""
    eprop_rule = args.eprop_rule
    if args.eprop_trace is not None:
        alias = {"text": "text", "released": "incoming"}[args.eprop_trace]
        print(f"spikenav train: warning: --eprop-trace is deprecated; use --eprop-rule {alias}", file=sys.stderr)
        if eprop_rule is not None and eprop_rule != alias:
            from spikenav.core.errors import SpikenavError

            raise SpikenavError(f"--eprop-trace {args.eprop_trace} is --eprop-rule {alias}, not {eprop_rule}")
        eprop_rule = alias
    return eprop_rule


def _set_rule(args, config, eprop_rule: str | None) -> None:
    """The E-prop rule, legs and exploration the flags give, on ``config`` (a resumed run keeps its own)."""
    rule = {
        k: v
        for k, v in (("eprop_rule", eprop_rule), ("eprop_legs", args.eprop_legs), ("exploration", args.exploration))
        if v is not None
    }
    if rule and args.resume:
        _check_resumed_rule(args.out, rule)
    for k, v in rule.items():
        setattr(config, k, v)
    if not args.resume:  # a new run states its choices; a resumed one keeps its saved ones
        config.eprop_rule = config.eprop_rule or "driven"
        config.exploration = config.exploration or "released"


def _recording(args):
    """The bag, MCAP log and live view of the run (a ``Recording``), or None without them."""
    if args.bag_format and not args.bag:
        from spikenav.core.errors import SpikenavError

        raise SpikenavError("--bag-format needs --bag PATH")
    if not (args.bag or args.mcap or args.live):
        return None
    from spikenav.runs.recording import Recording

    return Recording(bag=args.bag, bag_format=args.bag_format, mcap=args.mcap, live=args.live, port=args.port)


def _print_summary(summary, record) -> None:
    """The run's summary as text, with what was recorded."""
    print(
        f"{summary.trials} trials, {summary.timeouts} timeouts, {summary.sim_hours:.2f} h simulated in "
        f"{summary.wall_s:.1f} s; MSE vs truth {summary.mse_truth_first:.3f} -> {summary.mse_truth_last:.3f}"
    )
    if summary.faults:
        print("sensor faults: " + ", ".join(f"{k} {v}" for k, v in summary.faults.items()))
    print(f"model: {summary.model}")
    if record is not None and record.bag_info:
        print(
            f"bag: {record.bag_info['path']} ({record.bag_info['format']}, "
            f"{sum(record.bag_info['messages'].values())} messages, {record.bag_info['duration_s']:.0f} s); "
            f"start model: {record.start_model}"
        )
    if record is not None and record.mcap:
        print(f"mcap: {record.mcap}")


def _check_resumed_rule(out, rule: dict) -> None:
    """A resumed run keeps its E-prop rule: an explicit flag that differs is refused."""
    import json
    from pathlib import Path

    from spikenav.runs.folder import RunError

    try:
        saved = json.loads((Path(out) / "config.json").read_text())["config"]
    except (OSError, ValueError, KeyError, TypeError):
        return  # no readable run there: train() says so
    legacy = saved.get("eprop_trace") is not None and saved.get("eprop_rule") is None
    defaults = {
        "eprop_rule": {"released": "incoming"}.get(saved.get("eprop_trace"), "text") if legacy else "driven",
        "eprop_legs": "own",
        "exploration": "isotropic" if legacy else "released",
    }
    for k, v in rule.items():
        was = saved.get(k) or defaults[k]
        if v != was:
            raise RunError(f"{out} was trained with --{k.replace('_', '-')} {was}, not {v}")
