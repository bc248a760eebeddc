"""``spikenav ros2 run``: the ROS 1 node's loop (:func:`spikenav.ros.ros1.node.run_ros_node`) over ROS 2.

The run directory, calibration, resume, trials and every leg rule are the ROS 1 node's; only
the transport differs (:class:`spikenav.ros.ros2.link.Ros2Link`). With a pose source other than
GPS (``[pose] source = "tf"`` or ``"amcl"``) the robot is placed in the map frame, so a model
without a geographic origin (imported from a Nav2 map) runs. ``--drive goal`` sends each
waypoint to Nav2 as ``goal_pose`` and reads Nav2's ``cmd_vel`` as the control ticks (the ROS 1
node's ``move_base`` mode). ``--route-graph FILE`` keeps a Nav2 Route Server graph (GeoJSON) of
the learned costs up to date: rewritten atomically after every trial.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from spikenav.learning.agent import TrainSummary
from spikenav.ros.ros1.node import NodeOptions, run_options_of, run_ros_node
from spikenav.ros.ros1.topics import TopicConfigError
from spikenav.ros.ros2.link import Ros2Link
from spikenav.ros.ros2.topics import Ros2Topics, load_ros2_topics


@dataclass
class Ros2NodeOptions:
    """Settings of ``spikenav ros2 run`` (see its ``--help``)."""

    node: NodeOptions
    namespace: str = ""
    use_sim_time: bool = False
    route_graph: str | None = None

    @classmethod
    def from_args(cls, args) -> Ros2NodeOptions:
        """The options of `spikenav ros2 run` from its parsed arguments."""
        node = NodeOptions(
            **run_options_of(args),
            topics=load_ros2_topics(args.topics),
            drive="move_base" if args.drive == "goal" else "cmd_vel",
        )
        return cls(node, args.namespace, args.use_sim_time, args.route_graph)


def _notice(line: str) -> None:
    print(f"spikenav ros2 run: {line}", file=sys.stderr, flush=True)


def run_ros2_node(opts: Ros2NodeOptions, on_trial=None) -> TrainSummary:
    """Run (or resume) ``spikenav ros2 run``.

    Raises
    ------
    RunError, ModelFileError, TopicConfigError, TopicError, DdsError
    """
    n = opts.node
    if not isinstance(n.topics, Ros2Topics):
        raise TopicConfigError(
            "spikenav ros2 run needs a ROS 2 topic map (spikenav.ros.ros2.topics.load_ros2_topics), "
            f"got {type(n.topics).__name__}"
        )
    link = Ros2Link(
        n.topics,
        n.wait_s,
        _notice,
        namespace=opts.namespace,
        use_sim_time=opts.use_sim_time,
        listen_cmd=n.drive == "move_base",
        route_graph=opts.route_graph,
    )
    return run_ros_node(n, on_trial=on_trial, link=link)
