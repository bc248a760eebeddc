"""``spikenav ros sim|run``: the simulated park as a ROS 1 node, and the paper's loop as one."""

from __future__ import annotations

import argparse
import sys

from spikenav._util.outpolicy import Declaration, Output, declare, new_or_marked
from spikenav.cli.main import int_in_range, print_json, sub_commands
from spikenav.core.limits import MAX_TRIALS


def positive_float(text: str) -> float:
    """An argparse type: a finite number above 0.

    Raises
    ------
    argparse.ArgumentTypeError
        Not a number, or not positive and finite.
    """
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 < v < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def add_run_options(r: argparse.ArgumentParser) -> None:
    """The options of a learning run on a robot that ``ros run`` and ``ros2 run`` share."""
    r.add_argument("--trials", type=int_in_range(1, MAX_TRIALS), default=None, help="number of trials (default 350)")
    r.add_argument(
        "--seed", type=int_in_range(0, 2**63 - 1), default=None, help="seed of the goal sequence (default 0)"
    )
    r.add_argument("--resume", action="store_true", help="continue the run in --out (or start it when new)")


def add_sim_world_options(s: argparse.ArgumentParser, topics_help: str) -> None:
    """The park a simulator (``ros sim``, ``ros2 sim``) runs: ``--world``, ``--seed``, ``--topics``."""
    s.add_argument("--world", default="park", help="world name (default park)")
    s.add_argument(
        "--seed",
        type=int_in_range(0, 2**63 - 1),
        default=0,
        help="seed of the world, split as by `spikenav train --seed` (default 0)",
    )
    s.add_argument("--topics", default=None, metavar="FILE.toml", help=topics_help)


def add_realtime_option(s: argparse.ArgumentParser) -> None:
    """A simulator's ``--realtime FACTOR`` (instead of lock-step)."""
    s.add_argument(
        "--realtime",
        type=positive_float,
        default=None,
        metavar="FACTOR",
        help="run on a clock FACTOR times real time instead of in lock-step with cmd_vel",
    )


def add_faults_option(s: argparse.ArgumentParser) -> None:
    """A simulator's ``--faults SPEC`` (the park's sensor faults)."""
    s.add_argument("--faults", default=None, metavar="SPEC", help="sensor faults, as `spikenav train --faults`")


def add_write_model_option(s: argparse.ArgumentParser, run_command: str) -> None:
    """A simulator's ``--write-model`` (the park's map for ``run_command --model``)."""
    s.add_argument(
        "--write-model",
        default=None,
        metavar="FILE.npz",
        help=f"write the park's waypoint map (untrained) for `{run_command} --model` and exit",
    )


def add_duration_option(s: argparse.ArgumentParser) -> None:
    """A simulator's ``--duration S`` (simulated seconds)."""
    s.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        metavar="S",
        help="stop after S simulated seconds (default: until interrupted)",
    )


def add_wait_option(p: argparse.ArgumentParser, what: str) -> None:
    """``--wait S`` (default 15): the wall seconds to wait for ``what``."""
    p.add_argument(
        "--wait",
        type=positive_float,
        default=15.0,
        metavar="S",
        help=f"seconds (wall clock) to wait {what} (default 15)",
    )


def add_settle_option(p: argparse.ArgumentParser) -> None:
    """``--settle S``: under sim time, the wall seconds to wait for a sensor message that is due."""
    p.add_argument(
        "--settle",
        type=positive_float,
        default=None,
        metavar="S",
        help="under sim time, wall seconds to wait for a sensor message that is due before reading its "
        "stream as silent until it publishes again (default 1; raise it on a loaded machine for "
        "tick-exact lock-step)",
    )


def add_calibration_drives_option(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--calibration-drives N`` (2 to 10 000)."""
    p.add_argument("--calibration-drives", type=int_in_range(2, 10_000), default=None, help=help_text)


def add_json_option(p: argparse.ArgumentParser, help_text: str = "machine-readable summary") -> None:
    """``--json``."""
    p.add_argument("--json", action="store_true", help=help_text)


def register(sub) -> None:
    """Add the `spikenav ros` parser and its `sim` and `run` sub-commands to `sub`."""
    p = sub.add_parser(
        "ros",
        help="ROS 1 nodes: the simulated park (sim) and the learning loop on a robot (run)",
        description="ROS 1 (rospy) nodes. Needs ROS 1 from Debian packages: `make ros`.",
    )
    rs = sub_commands(p, "ros_command", "{sim,run}", missing="choose a ROS command: sim or run")
    _register_sim(rs)
    _register_run(rs)


def _register_sim(rs) -> None:
    s = rs.add_parser(
        "sim",
        help="the simulated park and robot as a ROS node, on simulated time",
        description="Publish the Jackal's topics (scan, feedback, imu, fix, odometry) from the "
        "simulated park on /clock time, and drive the robot by cmd_vel "
        "(or move_base goals).",
    )
    add_sim_world_options(s, "topic names (default: the authors' Jackal)")
    s.add_argument("--record", default=None, metavar="FILE.bag", help="record every message published (ROS 1 bag)")
    add_realtime_option(s)
    s.add_argument(
        "--strict",
        action="store_true",
        help="lock-step without fallbacks: wait for a node however long, then for every command "
        "however long (by default a tick waits 5 s for a driving node's command, else 0.2 s)",
    )
    add_faults_option(s)
    _add_injection_options(s)
    add_write_model_option(s, "ros run")
    add_duration_option(s)
    add_wait_option(s, "for the master, and in lock-step for a node to subscribe")
    add_json_option(s, "machine-readable summary at the end")
    s.set_defaults(func=run_sim)
    declare(s, declared_sim)


def _add_injection_options(s: argparse.ArgumentParser) -> None:
    """``ros sim``'s silenced sensors, clock jumps and message rates."""
    s.add_argument(
        "--silence",
        action="append",
        default=[],
        metavar="ROLE@T[+D]",
        help="stop publishing a sensor (scan, feedback, imu, fix, odometry) from sim second T on "
        "(for D seconds with +D)",
    )
    s.add_argument(
        "--time-jump",
        action="append",
        default=[],
        metavar="T:S",
        help="at sim second T, set the clock S seconds back (S > 0)",
    )
    s.add_argument(
        "--rates",
        default=None,
        metavar="ROLE=N,...",
        help="messages per 10 Hz tick for imu, feedback, odometry (default imu=10,feedback=5,odometry=5: "
        "100, 50, 50 Hz)",
    )


def _register_run(rs) -> None:
    r = rs.add_parser(
        "run",
        help="the paper's loop on a robot: Levy goal, SWP plan, drive, measure, E-prop",
        description="Learn cost maps on a ROS robot (or `spikenav ros sim`): plan with SWP, drive "
        "waypoint to waypoint by cmd_vel or move_base goals, measure each leg, update with "
        "E-prop. The run directory is that of `spikenav train`; --resume continues it.",
    )
    r.add_argument(
        "--model",
        required=True,
        help="the map to start from (its waypoints are where the robot drives): a model file, "
        "a run folder, or an authors' network pickle such as fixed_wgts.pkl",
    )
    r.add_argument("--out", required=True, help="run directory (trial store, checkpoints, model.npz)")
    r.add_argument("--topics", default=None, metavar="FILE.toml", help="topic names (default: the authors' Jackal)")
    add_run_options(r)
    r.add_argument(
        "--drive",
        choices=("cmd_vel", "move_base"),
        default="cmd_vel",
        help="drive by publishing cmd_vel (our waypoint controller) or goals for move_base",
    )
    r.add_argument(
        "--calibration",
        default=None,
        metavar="RUN/config.json|release",
        help="the sensor -> cost calibration of a training run, or `release` for the released code's "
        "fixed bands (the default on the authors' Jackal topic map); no calibration drives",
    )
    add_calibration_drives_option(
        r, "calibrate by this many random drives before the first trial (default with --topics: 8)"
    )
    add_wait_option(r, "for the master and each sensor's first message")
    add_settle_option(r)
    _add_run_outputs(r)
    add_json_option(r)
    r.set_defaults(func=run_node)
    declare(r, declared_run)


def _add_run_outputs(r: argparse.ArgumentParser) -> None:
    """``ros run``'s records of the run: the input bag, the Foxglove MCAP log and live server."""
    r.add_argument(
        "--record-inputs",
        default=None,
        metavar="FILE.bag",
        help="record every sensor message the node used, in the order used (ROS 1 bag)",
    )
    add_mcap_option(r)
    r.add_argument(
        "--live",
        action="store_true",
        help="serve the Foxglove WebSocket on 127.0.0.1 (subprotocols foxglove.sdk.v1 and "
        "foxglove.websocket.v1: Foxglove, Lichtblick)",
    )
    r.add_argument(
        "--keep", action="store_true", help="with --live: keep the server up after training until interrupted (Ctrl-C)"
    )
    r.add_argument(
        "--port",
        type=int_in_range(0, 65535),
        default=8765,
        help="port of the Foxglove WebSocket (default 8765; 0: any free one, printed)",
    )


def add_mcap_option(r: argparse.ArgumentParser) -> None:
    """``--mcap FILE.mcap`` (the run's Foxglove log)."""
    r.add_argument("--mcap", default=None, metavar="FILE.mcap", help="write the run's Foxglove MCAP log")


def declared_sim(args) -> Declaration:
    """Reads --topics; writes --record and --write-model."""
    outs = [
        Output(getattr(args, k), f"--{k.replace('_', '-')}")
        for k in ("record", "write_model")
        if getattr(args, k, None)
    ]
    return Declaration([args.topics], outs)


def declared_run(args) -> Declaration:
    """Reads --model, --topics, --calibration; writes the run folder (resumable), --record-inputs,
    --mcap and (``ros2 run``) --route-graph.
    """
    from spikenav.cli.train import RUN_OUTPUTS

    outs = [Output(args.out, "--out", kind="dir", files=RUN_OUTPUTS, owned=new_or_marked("config.json", ".lock"))]
    outs += [
        Output(getattr(args, k), f"--{k.replace('_', '-')}")
        for k in ("record_inputs", "mcap", "route_graph")
        if getattr(args, k, None)
    ]
    return Declaration([args.model, args.topics, getattr(args, "calibration", None)], outs, rollback=False)


def run_sim(args) -> int:
    """Run `spikenav ros sim` (needs rospy); returns the exit code."""
    from spikenav.ros.ros1.env import require_ros

    require_ros()
    from spikenav.ros.ros1.sim import SimOptions, run_sim_node

    summary = run_sim_node(SimOptions.from_args(args))
    if args.json and summary is not None:
        print_json(summary)
    return 0


def print_summary(summary, as_json: bool) -> None:
    """A node run's summary (``ros run``, ``ros2 run``): JSON, or two lines."""
    if as_json:
        print_json(summary.to_dict())
    else:
        print(
            f"{summary.trials} trials, {summary.timeouts} timeouts, {summary.sim_hours:.2f} h of robot time in "
            f"{summary.wall_s:.1f} s"
        )
        print(f"model: {summary.model}")
    sys.stdout.flush()


def run_node(args) -> int:
    """Run `spikenav ros run` (needs rospy); returns the exit code."""
    from spikenav.ros.ros1.env import require_ros

    require_ros()
    from spikenav.cli.progress import progress_bar
    from spikenav.ros.ros1.node import NodeOptions, run_ros_node

    opts = NodeOptions.from_args(args)
    printed = []

    def show(summary) -> None:
        printed.append(summary)
        print_summary(summary, args.json)

    with progress_bar("ros run", opts.trials or 350, enabled=not args.json) as update:
        summary = run_ros_node(
            opts, on_trial=lambda o, timeouts: update(trial=o.trial, timeouts=timeouts), on_summary=show
        )
    if not printed:
        show(summary)
    return 0
