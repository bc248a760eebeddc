"""ROS 1's Python libraries (``rospy``, ``genpy``, ``rosbag``, the message packages): imported here only.

They come with a ROS 1 install (``/opt/ros/noetic``, see :mod:`spikenav.ros.ros1.env`), not
from pip, so nothing in spikenav imports them at module level: the ROS 1 modules call the
functions below where they talk to ROS, and each imports its library on first use. Importing
this module costs nothing and works without ROS.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any


def rospy() -> ModuleType:
    """The ``rospy`` client library (imported on first call).

    Examples
    --------
    Skipped here: it needs a ROS 1 install.

    >>> from spikenav.ros.ros1.rospy_lib import rospy
    >>> rospy().is_shutdown()  # doctest: +SKIP
    False
    """
    import rospy as module

    return module


def genpy() -> ModuleType:
    """``genpy``, ROS 1's message runtime (``genpy.Time``, ``genpy.dynamic``; imported on first call)."""
    import genpy as module
    import genpy.dynamic

    return module


def rosbag() -> ModuleType:
    """``rosbag``, ROS 1's bag reader and writer (imported on first call)."""
    import rosbag as module  # type: ignore[import-untyped]  # ROS 1 package, no stubs; not yet in [tool.mypy]'s list

    return module


def topic_manager() -> Any:
    """The registry of this rospy node's publishers and subscribers (``rospy.impl.registration``)."""
    from rospy.impl.registration import get_topic_manager

    return get_topic_manager()


def msg_class(ros_type: str) -> Any:
    """The ROS 1 message class of ``pkg/Type`` (e.g. ``geometry_msgs/Twist``), its package imported on first call.

    Examples
    --------
    Skipped here: it needs a ROS 1 install.

    >>> from spikenav.ros.ros1.rospy_lib import msg_class
    >>> msg_class("geometry_msgs/Twist")().linear.x  # doctest: +SKIP
    0.0
    """
    pkg, name = ros_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def time_from_sec(seconds: float) -> Any:
    """A ``rospy.Time`` of ``seconds`` (clamped at 0: ROS 1 stamps are unsigned)."""
    return rospy().Time.from_sec(max(seconds, 0.0))
