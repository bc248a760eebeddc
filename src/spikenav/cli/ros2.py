"""``spikenav ros2 sim|run``: the simulated park and the paper's loop as ROS 2 participants (DDS)."""

from __future__ import annotations

from spikenav._util.outpolicy import declare
from spikenav.cli.main import int_in_range, print_json, sub_commands
from spikenav.cli.ros import _positive_float, add_run_options, declared_run, declared_sim, print_summary

_TOPICS_HELP = (
    "topic map (TOML; default: Clearpath's ROS 2 Jackal, relative to --namespace; "
    "see spikenav/ros2/clearpath_jackal.toml)"
)


def register(sub) -> None:
    p = sub.add_parser(
        "ros2",
        help="ROS 2 over DDS: the simulated park (sim) and the learning loop on a robot (run)",
        description="ROS 2 (Jazzy) participants speaking DDS directly (Cyclone DDS, no rclpy): "
        "`make ros2` or the `ros2` extra. The domain is ROS_DOMAIN_ID; DDS settings "
        "(interfaces, peers) come from CYCLONEDDS_URI.",
    )
    rs = sub_commands(p, "ros2_command", "{sim,run}", missing="choose a ROS 2 command: sim or run")

    s = rs.add_parser(
        "sim",
        help="the simulated park and robot as a ROS 2 participant, on /clock time",
        description="Publish a ROS 2 Jackal's topics (scan, motor feedback, IMU, GPS fix, odometry, "
        "TF) from the simulated park on /clock, driven by cmd_vel or goal_pose.",
    )
    s.add_argument("--world", default="park", help="world name (default park)")
    s.add_argument(
        "--seed",
        type=int_in_range(0, 2**63 - 1),
        default=0,
        help="seed of the world, split as by `spikenav train --seed` (default 0)",
    )
    s.add_argument("--topics", default=None, metavar="FILE.toml", help=_TOPICS_HELP)
    s.add_argument("--namespace", default="", help="ROS 2 namespace of the robot's topics (e.g. /j100_0000)")
    s.add_argument("--faults", default=None, metavar="SPEC", help="sensor faults, as `spikenav train --faults`")
    s.add_argument(
        "--realtime",
        type=_positive_float,
        default=None,
        metavar="FACTOR",
        help="run on a clock FACTOR times real time instead of in lock-step with cmd_vel",
    )
    s.add_argument(
        "--duration",
        type=_positive_float,
        default=None,
        metavar="S",
        help="stop after S simulated seconds (default: until interrupted)",
    )
    s.add_argument(
        "--wait",
        type=_positive_float,
        default=15.0,
        metavar="S",
        help="seconds (wall clock) to wait in lock-step for a node to read /clock (default 15)",
    )
    s.add_argument(
        "--calibration-drives",
        type=int_in_range(2, 10_000),
        default=None,
        help="the park's calibration drives before the first tick (default 40, as `spikenav train`; "
        "fewer start sooner, with the park then not in `train`'s state)",
    )
    s.add_argument(
        "--write-model",
        default=None,
        metavar="FILE.npz",
        help="write the park's waypoint map (untrained) for `ros2 run --model` and exit",
    )
    s.add_argument("--json", action="store_true", help="machine-readable summary at the end")
    s.set_defaults(func=run_sim)
    declare(s, declared_sim)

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
    r.add_argument("--namespace", default="", help="ROS 2 namespace of the robot's topics (e.g. /j100_0000)")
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
    r.add_argument(
        "--calibration-drives",
        type=int_in_range(2, 10_000),
        default=None,
        help="random calibration drives before the first trial (default 40)",
    )
    r.add_argument(
        "--wait",
        type=_positive_float,
        default=15.0,
        metavar="S",
        help="seconds (wall clock) to wait for each stream's first message (default 15)",
    )
    r.add_argument("--mcap", default=None, metavar="FILE.mcap", help="write the run's Foxglove MCAP log")
    r.add_argument(
        "--route-graph",
        default=None,
        metavar="FILE.geojson",
        help="keep a Nav2 Route Server graph of the learned edge costs (as export-graph writes it), "
        "rewritten atomically after every trial",
    )
    r.add_argument("--json", action="store_true", help="machine-readable summary")
    r.set_defaults(func=run_node)
    declare(r, declared_run)


def _require():
    from spikenav.ros.ros2.env import require_ros2

    require_ros2()


def run_sim(args) -> int:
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
