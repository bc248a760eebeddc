"""ROS messages <-> robot units (``docs/robot.md``), by field name.

The functions read fields by name, so they take rospy messages and ``rosbags`` messages
alike (the two differ only in how a stamp is spelt: :func:`stamp_ns`).

* ``sensor_msgs/Imu``: orientation quaternion -> roll, pitch (nose up), yaw through
  :mod:`spikenav.robot.units` (the park reads its own IMU the same way, so the floats agree);
  ``upside_down`` (the authors' Jackal) shifts roll by pi and mirrors pitch and yaw.
* ``sensor_msgs/NavSatFix``: latitude/longitude -> local east/north metres at the map's
  geodetic origin; no fix (status -1) or a non-finite coordinate is NaN.
* ``jackal_msgs/Feedback``: ``drivers[0].current`` (left), ``drivers[1].current`` (right).
* ``nav_msgs/Odometry``: ``twist.twist.linear.x`` (wheel forward speed).
* ``sensor_msgs/LaserScan``: ``ranges`` as float32.
"""

from __future__ import annotations

import math

import numpy as np

from spikenav.core.graph import enu_to_geodetic, geodetic_to_enu
from spikenav.robot.units import rpy_from_quat, rpy_from_quats, yaw_of, yaw_quat

__all__ = [
    "stamp_ns",
    "imu_reading",
    "pose_reading",
    "fix_xy",
    "latlon",
    "feedback_currents",
    "odom_speed",
    "scan_ranges",
    "yaw_of",
    "yaw_quat",
]


def stamp_ns(stamp) -> int:
    """Integer nanoseconds of a ROS 1 time (rospy ``secs/nsecs`` or rosbags ``sec/nanosec``)."""
    if hasattr(stamp, "secs"):
        return int(stamp.secs) * 1_000_000_000 + int(stamp.nsecs)
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def imu_reading(msg, upside_down: bool = False) -> tuple[float, float, float]:
    """(roll left side up, pitch nose up, yaw CCW from east) of a ``sensor_msgs/Imu``."""
    q = msg.orientation
    if upside_down:
        r = rpy_from_quats(np.array([[q.x, q.y, q.z, q.w]], dtype=np.float64), True)[0]
        return float(r[0]), float(r[1]), float(r[2])
    roll, pitch, yaw = rpy_from_quat(float(q.x), float(q.y), float(q.z), float(q.w))
    return roll, pitch, yaw


def pose_reading(msg) -> tuple[float, float, float]:
    """(x, y, heading) of a ``geometry_msgs/PoseWithCovarianceStamped`` (``initialpose``)."""
    p = msg.pose.pose
    o = p.orientation
    return float(p.position.x), float(p.position.y), yaw_of((o.x, o.y, o.z, o.w))


def fix_xy(msg, origin) -> tuple[float, float]:
    """Local east/north metres of a ``sensor_msgs/NavSatFix`` (NaN, NaN without a fix)."""
    lat, lon = float(msg.latitude), float(msg.longitude)
    if msg.status.status < 0 or not (math.isfinite(lat) and math.isfinite(lon)):
        return math.nan, math.nan
    e = geodetic_to_enu(np.array([[lat, lon]]), origin)
    return float(e[0, 0]), float(e[0, 1])


def latlon(x: float, y: float, origin) -> tuple[float, float]:
    """(lat, lon) degrees of local east/north metres (NaN stays NaN)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return math.nan, math.nan
    g = enu_to_geodetic(np.array([[x, y]]), origin)
    return float(g[0, 0]), float(g[0, 1])


def feedback_currents(msg) -> tuple[float, float]:
    """(left, right) driver currents of a ``jackal_msgs/Feedback``."""
    return float(msg.drivers[0].current), float(msg.drivers[1].current)


def odom_speed(msg) -> float:
    """Forward wheel speed of a ``nav_msgs/Odometry``."""
    return float(msg.twist.twist.linear.x)


def scan_ranges(msg) -> np.ndarray:
    """Ranges of a ``sensor_msgs/LaserScan`` as float32."""
    return np.asarray(msg.ranges, dtype=np.float32)
