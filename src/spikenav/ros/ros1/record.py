"""``--record-inputs``: every input the node used, in the order used, as a ROS 1 bag.

Sensor messages are written as received, with their header stamp (and the bag time) set to
the *use stamp* (:mod:`spikenav.ros.ros1.pipeline`; equal to the header stamp in an ordinary run).
The node's own events are written as the messages a recording would hold: each control tick
as the ``geometry_msgs/Twist`` it commanded (``cmd_vel``), the start estimate as a
``geometry_msgs/PoseWithCovarianceStamped`` on ``initialpose``, and each plan (intent) as a
``nav_msgs/Path`` through its waypoints on the path topic. Replaying the bag through the
shared robot (:func:`spikenav.robot.replay.measure`) gives the node's readings.
"""

from __future__ import annotations

from spikenav.robot.streams import K_CMD, K_CURRENT, K_FIX, K_IMU, K_ODOM, K_PLAN, K_POSE, K_SCAN
from spikenav.ros.ros1 import convert
from spikenav.ros.ros1.rospy_lib import genpy, msg_class, rosbag

_SENSOR_ROLE = {K_IMU: "imu", K_SCAN: "scan", K_FIX: "fix", K_CURRENT: "feedback", K_ODOM: "odometry"}


class InputRecorder:
    """Write the used inputs to ``path`` (a ROS 1 bag, via rosbag).

    Parameters
    ----------
    path : str
    topics : TopicMap
    graph : WaypointGraph
        Plans are written as paths through its waypoints.
    resolve : callable
        Topic name -> resolved name (rospy's).
    """

    def __init__(self, path: str, topics, graph, resolve):

        self.bag = rosbag().Bag(str(path), "w")
        self.topics, self.graph, self.resolve = topics, graph, resolve
        self.count = 0

    def __call__(self, kind: int, t_ns: int, item) -> None:
        """Write one used input to the bag at ``t_ns`` (a negative stamp writes time 0).

        Parameters
        ----------
        kind : int
            What ``item`` is: a sensor message (its role's topic), ``K_CMD`` ``(v, w)`` as ``cmd_vel``,
            ``K_POSE`` an ``initialpose`` message or ``(x, y, heading)`` of the node's placement, or
            ``K_PLAN`` a plan's waypoint nodes as ``plan``.
        t_ns : int
            Node time in nanoseconds; sensor messages are restamped with it.
        item : object
            The message or value.
        """
        t = genpy().Time(nsecs=int(t_ns)) if t_ns >= 0 else genpy().Time()
        if kind in _SENSOR_ROLE:
            role = _SENSOR_ROLE[kind]
            item.header.stamp = t
            self.bag.write(self.resolve(self.topics.name(role)), item, t=t)
        elif kind == K_CMD:
            m = msg_class("geometry_msgs/Twist")()
            m.linear.x, m.angular.z = float(item[0]), float(item[1])
            self.bag.write(self.resolve(self.topics.name("cmd_vel")), m, t=t)
        elif kind == K_POSE and not isinstance(item, tuple):  # an initialpose message received
            item.header.stamp = t
            self.bag.write(self.resolve(self.topics.name("initialpose")), item, t=t)
        elif kind == K_POSE:  # the node placed the robot at its first fix
            m = msg_class("geometry_msgs/PoseWithCovarianceStamped")()
            m.header.stamp, m.header.frame_id = t, "map"
            m.pose.pose.position.x, m.pose.pose.position.y = float(item[0]), float(item[1])
            qx, qy, qz, qw = convert.yaw_quat(float(item[2]))
            o = m.pose.pose.orientation
            o.x, o.y, o.z, o.w = qx, qy, qz, qw
            self.bag.write(self.resolve(self.topics.name("initialpose")), m, t=t)
        elif kind == K_PLAN:
            from spikenav.ros.ros1.viz import path_msg

            self.bag.write(self.resolve(self.topics.name("plan")), path_msg(self.graph, item, t), t=t)
        self.count += 1

    def close(self) -> None:
        """Close the bag (its index is written then)."""
        self.bag.close()
