"""spikenav on ROS: :mod:`.ros1` (rospy, a real roscore) and :mod:`.ros2` (DDS without rclpy).

Both run the same node loop (:mod:`spikenav.ros.ros1.node`) over a link per middleware. Each
subpackage exports its own API; importing them imports neither rospy nor Cyclone DDS.
"""

from spikenav.ros import ros1, ros2

__all__ = ["ros1", "ros2"]
