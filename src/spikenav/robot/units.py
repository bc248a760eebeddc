"""Conversions between ROS message fields and robot units, compiled so every path agrees bit for bit.

The simulated IMU reports its orientation as a quaternion and the drivers report float32
currents, like the real messages; the robot reads them through these functions in-process and
from a bag alike, so a recorded drive replays with the very same floats.

GPS fixes are read to the millimetre (:func:`fix_mm`): a fix that travels as latitude and
longitude (``sensor_msgs/NavSatFix``, a bag) comes back within ~1e-9 m of where it left, and
the sensors report on the same millimetre grid, so the robot reads the very same float
whichever way the fix came.

ROS (REP 103) body axes: x forward, y left, z up; pitch about y is positive nose *down*. Robot
units: pitch positive nose up (:mod:`spikenav.robot.streams`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from spikenav.robot.arrays import FloatArray

#: A quaternion (x, y, z, w).
Quat = tuple[float, float, float, float]

#: Resolution of a position fix as the robot reads it (m); far below the 1.2 m GPS error.
FIX_RESOLUTION_M = 1e-3


@njit(cache=True)
def fix_mm(v: float) -> float:
    """A fix coordinate (m) on the millimetre grid; NaN stays NaN.

    Idempotent, and a value within 0.5 mm of a grid point maps to that very point, so the
    sub-nanometre error of a round trip through WGS84 never changes a reading.
    """
    return float(np.floor(v * 1000.0 + 0.5) / 1000.0)


@njit(cache=True)
def quat_from_rpy(roll: float, pitch_ros: float, yaw: float) -> Quat:
    """(x, y, z, w) of the ZYX rotation roll, pitch (REP 103), yaw."""
    cr = math.cos(0.5 * roll)
    sr = math.sin(0.5 * roll)
    cp = math.cos(0.5 * pitch_ros)
    sp = math.sin(0.5 * pitch_ros)
    cy = math.cos(0.5 * yaw)
    sy = math.sin(0.5 * yaw)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


@njit(cache=True)
def rpy_from_quat(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """(roll, pitch nose-up, yaw) in robot units from an orientation quaternion."""
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    pitch_ros = math.asin(s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, -pitch_ros, yaw


@njit(cache=True)
def rpy_from_quats(q: FloatArray, upside_down: bool) -> FloatArray:
    """(n, 3) roll, pitch (nose up), yaw from (n, 4) quaternions x, y, z, w.

    ``upside_down``: the IMU is mounted upside down (the paper's Jackal): roll reads about
    +/-pi on flat ground and is shifted by pi.
    """
    out = np.empty((q.shape[0], 3))
    for k in range(q.shape[0]):
        r, p, y = rpy_from_quat(q[k, 0], q[k, 1], q[k, 2], q[k, 3])
        if upside_down:  # rotated pi about the forward axis: roll shifted by pi, pitch and yaw mirrored
            r = (r + 2.0 * math.pi) % (2.0 * math.pi) - math.pi
            p = -p
            y = -y
        out[k, 0] = r
        out[k, 1] = p
        out[k, 2] = y
    return out


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """The quaternion of a heading (x, y, z, w), as a pose message carries it."""
    return quat_from_rpy(0.0, 0.0, float(yaw))


def yaw_of(q: Sequence[float] | FloatArray) -> float:
    """Heading of a quaternion (x, y, z, w), as the robot reads a pose message."""
    return float(rpy_from_quat(float(q[0]), float(q[1]), float(q[2]), float(q[3]))[2])


def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a * b`` of two quaternions (x, y, z, w): ``b``'s rotation, then ``a``'s.

    Examples
    --------
    >>> from spikenav.robot.units import quat_mul
    >>> quat_mul((0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 0.0))
    (0.0, 0.0, 1.0, 0.0)
    """
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def body_rates(q0: Quat, q1: Quat, dt: float) -> tuple[float, float, float]:
    """Angular velocity (rad/s, body frame x forward, y left, z up) turning orientation ``q0``
    into ``q1`` (x, y, z, w; body to world) at a constant rate over ``dt`` seconds: a gyro's reading.
    """
    dx, dy, dz, dw = quat_mul((-q0[0], -q0[1], -q0[2], q0[3]), q1)
    if dw < 0.0:  # the short way round
        dx, dy, dz, dw = -dx, -dy, -dz, -dw
    s = math.sqrt(dx * dx + dy * dy + dz * dz)
    if s < 1e-12 or dt <= 0.0:
        return 0.0, 0.0, 0.0
    k = 2.0 * math.atan2(s, dw) / (s * dt)
    return dx * k, dy * k, dz * k


def specific_force(
    q: Quat, forward_mps2: float = 0.0, left_mps2: float = 0.0, g: float = 9.80665
) -> tuple[float, float, float]:
    """What an accelerometer at orientation ``q`` (x, y, z, w; body to world) reads, m/s^2 in
    the body frame: gravity's reaction (+g up when level, -g on z upside down) plus the motion's
    forward and sideways (centripetal) acceleration.
    """
    x, y, z, w = q
    # the world's up axis in the body frame: the third row of the rotation matrix
    ux, uy, uz = 2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)
    return g * ux + forward_mps2, g * uy + left_mps2, g * uz
