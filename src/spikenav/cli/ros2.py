"""``spikenav ros2 sim|run``: the simulated park and the paper's loop as ROS 2 participants (DDS)."""

from __future__ import annotations

import argparse

from spikenav._util.outpolicy import declare
from spikenav.cli.main import print_json, sub_commands
from spikenav.cli.ros import (
    add_calibration_drives_option,
    add_duration_option,
    add_faults_option,
    add_json_option,
    add_mcap_option,
    add_realtime_option,
    add_run_options,
    add_settle_option,
    add_sim_world_options,
    add_wait_option,
    add_write_model_option,
    declared_run,
    declared_sim,
    print_summary,
)

_TOPICS_HELP = (
    "topic map (TOML; default: Clearpath's ROS 2 Jackal, relative to --namespace; "
    "see spikenav/ros2/clearpath_jackal.toml)"
)


def register(sub) -> None:
    """Add the `spikenav ros2` parser and its `sim` and `run` sub-commands to `sub`."""
    p = sub.add_parser(
        "ros2",
        help="ROS 2 over DDS: the simulated park (sim) and the learning loop on a robot (run)",
        description="ROS 2 (Jazzy) participants speaking DDS directly (Cyclone DDS, no rclpy): "
        "`make ros2` or the `ros2` extra. The domain is ROS_DOMAIN_ID; DDS settings "
        "(interfaces, peers) come from CYCLONEDDS_URI.",
    )
    rs = sub_commands(p, "ros2_command", "{sim,run}", missing="choose a ROS 2 command: sim or run")
    _register_sim(rs)
    _register_run(rs)


def _add_namespace_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--namespace", default="", help="ROS 2 namespace of the robot's topics (e.g. /j100_0000)")


def _register_sim(rs) -> None:
    s = rs.add_parser(
        "sim",
        help="the simulated park and robot as a ROS 2 participant, on /clock time",
        description="Publish a ROS 2 Jackal's topics (scan, motor feedback, IMU, GPS fix, odometry, "
        "TF) from the simulated park on /clock, driven by cmd_vel or goal_pose.",
    )
    add_sim_world_options(s, _TOPICS_HELP)
    _add_namespace_option(s)
    add_faults_option(s)
    add_realtime_option(s)
    add_duration_option(s)
    add_wait_option(s, "in lock-step for a node to read /clock")
    add_calibration_drives_option(
        s,
        "the park's calibration drives before the first tick (default 40, as `spikenav train`; "
        "fewer start sooner, with the park then not in `train`'s state)",
    )
    add_write_model_option(s, "ros2 run")
    add_json_option(s, "machine-readable summary at the end")
    s.set_defaults(func=run_sim)
    declare(s, declared_sim)


def _register_run(rs) -> None:
    r = rs.add_parser(
        "run",
        help="the paper's loop on a ROS 2 robot: Levy goal, SWP plan, drive, measure, E-prop",
        description="Learn cost maps on a ROS 2 robot (or `spikenav ros2 sim`), as `spikenav ros run` "
        "does on ROS 1: the same loop, run directory and --resume.",
    )
    r.add_argument(
        "--model",
        required=True,
        help="the map to start from: a model file, a run folder, or an authors' network pickle",
    )
    r.add_argument("--out", required=True, help="run directory (trial store, checkpoints, model.npz)")
    r.add_argument("--topics", default=None, metavar="FILE.toml", help=_TOPICS_HELP)
    _add_namespace_option(r)
    r.add_argument("--use-sim-time", action="store_true", help="tick on /clock (a simulator), as ROS 2's use_sim_time")
    add_run_options(r)
    r.add_argument(
        "--drive",
        choices=("cmd_vel", "goal"),
        default="cmd_vel",
        help="drive by cmd_vel (our waypoint controller) or by Nav2 goals on goal_pose",
    )
    r.add_argument(
        "--calibration",
        default=None,
        metavar="RUN/config.json",
        help="take the sensor -> cost calibration from a training run instead of calibration drives",
    )
    add_calibration_drives_option(r, "random calibration drives before the first trial (default 40)")
    add_wait_option(r, "for each stream's first message")
    add_settle_option(r)
    add_mcap_option(r)
    r.add_argument(
        "--route-graph",
        default=None,
        metavar="FILE.geojson",
        help="keep a Nav2 Route Server graph of the learned edge costs (as export-graph writes it), "
        "rewritten atomically after every trial",
    )
    add_json_option(r)
    r.set_defaults(func=run_node)
    declare(r, declared_run)


def _require():
    from spikenav.ros.ros2.env import require_ros2

    require_ros2()


def run_sim(args) -> int:
    """Run `spikenav ros2 sim` (needs cyclonedds and rosbags); returns the exit code."""
    _require()
    from spikenav.ros.ros2.sim import Ros2SimOptions, run_ros2_sim
    from spikenav.ros.ros2.topics import load_ros2_topics

    opts = Ros2SimOptions(
        world=args.world,
        seed=args.seed,
        topics=load_ros2_topics(args.topics),
        namespace=args.namespace,
        faults=args.faults,
        duration=args.duration,
        realtime=args.realtime,
        wait_s=args.wait,
        write_model=args.write_model,
        calibration_drives=args.calibration_drives,
    )
    summary = run_ros2_sim(opts)
    if args.json:
        print_json(summary)
    return 0


def run_node(args) -> int:
    """Run `spikenav ros2 run` (needs cyclonedds and rosbags); returns the exit code."""
    _require()
    from spikenav.cli.progress import progress_bar
    from spikenav.ros.ros2.node import Ros2NodeOptions, run_ros2_node

    if args.route_graph:
        from spikenav.formats.nav2.outputs import check_outputs

        (args.route_graph,) = (str(p) for p in check_outputs([args.route_graph], [args.model], "--route-graph"))
    opts = Ros2NodeOptions.from_args(args)
    with progress_bar("ros2 run", opts.node.trials or 350, enabled=not args.json) as update:
        summary = run_ros2_node(opts, on_trial=lambda o, timeouts: update(trial=o.trial, timeouts=timeouts))
    print_summary(summary, args.json)
    return 0
