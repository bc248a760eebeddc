"""``jackal_msgs`` for rospy, generated at run time with genpy from the published field list.

No Debian or PyPI package ships ``jackal_msgs``; the message definitions below are the
fields listed in the project's ROS notes (Clearpath's ``jackal_msgs``), in that order. genpy
computes the MD5 sum from the text exactly as catkin would, so these classes talk to real
Jackal drivers and read their bags.
"""

from __future__ import annotations

from functools import lru_cache

from spikenav.ros.ros1.rospy_lib import genpy

DRIVE_FEEDBACK = """\
float32 current
float32 bridge_temperature
float32 motor_temperature
float32 measured_speed
float32 measured_travel
bool driver_fault
"""

FEEDBACK = """\
Header header
jackal_msgs/DriveFeedback[2] drivers
float32 pcb_temperature
float32 mcu_temperature
uint8 commanded_mode
uint8 actual_mode
"""

_HEADER = """\
uint32 seq
time stamp
string frame_id
"""

_SEP = "=" * 80 + "\n"


def feedback_definition() -> str:
    """The full (dependency-concatenated) definition of ``jackal_msgs/Feedback``, as in a bag."""
    return (
        FEEDBACK
        + _SEP
        + "MSG: std_msgs/Header\n"
        + _HEADER
        + _SEP
        + "MSG: jackal_msgs/DriveFeedback\n"
        + DRIVE_FEEDBACK
    )


@lru_cache(maxsize=1)
def classes() -> tuple[type, type]:
    """``(Feedback, DriveFeedback)`` message classes (rospy/genpy), generated once per process."""
    from spikenav.ros.ros1.env import require_ros

    require_ros()
    types = genpy().dynamic.generate_dynamic("jackal_msgs/Feedback", feedback_definition())
    return types["jackal_msgs/Feedback"], types["jackal_msgs/DriveFeedback"]
