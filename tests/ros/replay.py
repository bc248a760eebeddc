"""A node's recorded inputs (``--record-inputs``) as robot streams, replayed by the shared robot."""

from __future__ import annotations

import numpy as np

from spikenav.robot.replay import measure
from spikenav.robot.streams import (CmdStream, CurrentStream, FixStream, ImuStream, OdomStream, PlanStream, PoseStream,
                                    ScanStream, Streams)
from spikenav.ros import convert
from spikenav.ros.topics import default_topics


def replay_bag(path, graph, topics=None):
    """Read the bag with rosbag, convert each message to robot units, ``robot.replay.measure`` it."""
    import rosbag

    t = topics or default_topics()
    name = {role: ("/" + t.name(role)).replace("//", "/") for role in
            ("imu", "scan", "fix", "cmd_vel", "feedback", "odometry", "initialpose", "path")}
    d = {k: [] for k in ("imu", "scan", "fix", "cmd", "current", "odom", "pose", "plan")}
    with rosbag.Bag(str(path)) as bag:
        for topic, msg, stamp in bag.read_messages():
            ns = stamp.to_nsec()
            if topic == name["imu"]:
                d["imu"].append((ns, *convert.imu_reading(msg)))
            elif topic == name["scan"]:
                d["scan"].append((ns, convert.scan_ranges(msg)))
            elif topic == name["fix"]:
                d["fix"].append((ns, *convert.fix_xy(msg, graph.origin)))
            elif topic == name["cmd_vel"]:
                d["cmd"].append((ns, msg.linear.x, msg.angular.z))
            elif topic == name["feedback"]:
                d["current"].append((ns, *convert.feedback_currents(msg)))
            elif topic == name["odometry"]:
                d["odom"].append((ns, convert.odom_speed(msg)))
            elif topic == name["initialpose"]:
                d["pose"].append((ns, *convert.pose_reading(msg)))
            elif topic == name["path"]:
                xy = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses])
                d["plan"].append((ns, [int(np.argmin(np.hypot(*(graph.xy - p).T))) for p in xy]))

    def col(k, i):
        return np.array([r[i] for r in d[k]])

    s = Streams(imu=ImuStream(t=col("imu", 0), roll=col("imu", 1), pitch=col("imu", 2), yaw=col("imu", 3)),
                scan=ScanStream(t=col("scan", 0), ranges=np.stack([r[1] for r in d["scan"]])),
                fix=FixStream(t=col("fix", 0), x=col("fix", 1), y=col("fix", 2)),
                cmd=CmdStream(t=col("cmd", 0), v=col("cmd", 1), w=col("cmd", 2)),
                current=CurrentStream(t=col("current", 0), left=col("current", 1), right=col("current", 2)),
                odom=OdomStream(t=col("odom", 0), v=col("odom", 1)),
                pose=PoseStream(t=col("pose", 0), x=col("pose", 1), y=col("pose", 2), yaw=col("pose", 3)),
                plan=PlanStream(t=col("plan", 0), offsets=np.cumsum([0] + [len(r[1]) for r in d["plan"]]),
                                nodes=np.concatenate([r[1] for r in d["plan"]])))
    return measure(s, t.robot_config(), graph.xy, intent=True)
