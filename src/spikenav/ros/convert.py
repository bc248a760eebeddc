"""ROS messages <-> robot units (``docs/robot.md``), by field name.

The functions read fields by name, so they take rospy messages and ``rosbags`` messages
alike (the two differ only in how a stamp is spelt: :func:`stamp_ns`).

* ``sensor_msgs/Imu``: orientation quaternion -> roll, pitch, yaw (REP 103, ZYX). REP 103 pitch
  is nose down; the robot's is nose up, so its sign is flipped. A roll within 90 deg of +/-pi
  means the IMU is mounted upside down (as on the authors' Jackal): roll is shifted by pi, as
  the released robot code did.
* ``sensor_msgs/NavSatFix``: latitude/longitude -> local east/north metres at the map's
  geodetic origin; no fix (status -1) or a non-finite coordinate is NaN.
* ``jackal_msgs/Feedback``: ``drivers[0].current`` (left), ``drivers[1].current`` (right).
* ``nav_msgs/Odometry``: ``twist.twist.linear.x`` (wheel forward speed).
* ``sensor_msgs/LaserScan``: ``ranges`` as float32.
"""

from __future__ import annotations

import math

import numpy as np

from ..graph import enu_to_geodetic, geodetic_to_enu


def stamp_ns(stamp) -> int:
    """Integer nanoseconds of a ROS 1 time (rospy ``secs/nsecs`` or rosbags ``sec/nanosec``)."""
    if hasattr(stamp, "secs"):
        return int(stamp.secs) * 1_000_000_000 + int(stamp.nsecs)
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def quaternion_to_rpy(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """REP 103 roll, pitch (nose down), yaw of a unit quaternion (ZYX Euler angles)."""
    sinr = 2.0 * (w * x + y * z)
    cosr = 1.0 - 2.0 * (x * x + y * y)
    roll = math.atan2(sinr, cosr)
    sinp = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    pitch = math.asin(sinp)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of REP 103 roll, pitch (nose down), yaw (ZYX)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def imu_reading(msg) -> tuple[float, float, float]:
    """(roll left side up, pitch nose up, yaw CCW from east) of a ``sensor_msgs/Imu``."""
    q = msg.orientation
    roll, pitch, yaw = quaternion_to_rpy(q.x, q.y, q.z, q.w)
    if abs(roll) > math.pi / 2:  # mounted upside down: flat ground reads +/-pi
        roll = roll - math.copysign(math.pi, roll)
    return roll, -pitch, yaw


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
