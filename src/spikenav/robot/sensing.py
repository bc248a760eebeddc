"""Readings in, guarded readings and the position estimate out (compiled, one call per message).

Each handler takes the robot state ``R`` (:mod:`spikenav.robot.state`), the parameter vector
``P`` (:class:`~spikenav.robot.params.RobotConfig`), the leg accumulators ``L``
(:mod:`spikenav.robot.legs`), the handled-reading counters ``hc`` and the message's fields in
robot units (metres, radians, amperes, seconds since the previous message of the same stream).

The guards (documented in :mod:`spikenav.worlds.park.faults`): a non-finite fix is dropped and a fix
farther than the robot could have driven from the last good one is rejected; a tilt beyond the
limit or a heading off the gyro prediction is replaced by the last good / predicted one; a
current outside ``[0, limit]`` by the last good one.
"""

from __future__ import annotations

import math

from numba import njit

from spikenav.robot.arrays import FloatArray, IntArray
from spikenav.robot.legs import L_CUR, L_NCUR, L_NSLOPE, L_SLOPE
from spikenav.robot.params import P_CUR_LIMIT, P_GPS_ALPHA, P_GPS_GATE, P_HEAD_GATE, P_SPEED, P_TILT_LIMIT
from spikenav.robot.state import (
    EX,
    EY,
    H_CURRENT_HELD,
    H_GPS_HELD,
    H_GPS_REJECTED,
    H_IMU_HEADING_HELD,
    H_IMU_HELD,
    H_IMU_TILT_HELD,
    HPREV,
    LCUR,
    LGAGE,
    LGX,
    LGY,
    LPITCH,
    LROLL,
    PM,
    PSIM,
    RM,
    WCMD,
)
from spikenav.robot.units import fix_mm


@njit(cache=True)
def wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def on_imu(
    R: FloatArray, P: FloatArray, L: FloatArray, hc: IntArray, dt: float, pitch: float, roll: float, yaw: float
) -> None:
    """An IMU reading (pitch nose-up, roll left-side-up, yaw CCW from east), ``dt`` after the last one.

    Guards the reading, keeps it as the heading and tilt in use, adds ``|pitch| + |roll|`` to
    the leg's slope, and advances the age of the last good fix by ``dt`` (the IMU is the
    robot's clock).
    """
    R[LGAGE] += dt
    if not (abs(pitch) <= P[P_TILT_LIMIT]):
        pitch = R[LPITCH]
        hc[H_IMU_HELD] += 1
        hc[H_IMU_TILT_HELD] += 1
    R[LPITCH] = pitch
    if not (abs(roll) <= P[P_TILT_LIMIT]):
        roll = R[LROLL]
        hc[H_IMU_HELD] += 1
        hc[H_IMU_TILT_HELD] += 1
    R[LROLL] = roll
    predicted = R[HPREV] + R[WCMD] * dt
    if not (abs(wrap(yaw - predicted)) <= P[P_HEAD_GATE]):
        yaw = predicted
        hc[H_IMU_HELD] += 1
        hc[H_IMU_HEADING_HELD] += 1
    R[HPREV] = yaw
    R[PM] = pitch
    R[RM] = roll
    R[PSIM] = yaw
    L[L_SLOPE] += abs(pitch) + abs(roll)
    L[L_NSLOPE] += 1.0


@njit(cache=True)
def on_fix(R: FloatArray, P: FloatArray, hc: IntArray, fx: float, fy: float) -> None:
    """A position fix in local east/north metres (NaN: no fix); blended into the estimate if plausible.

    The fix is read to the millimetre (:func:`~spikenav.robot.units.fix_mm`), so a fix that
    came through latitude and longitude reads exactly as one that came in metres.
    """
    fx = fix_mm(fx)
    fy = fix_mm(fy)
    if not (math.isfinite(fx) and math.isfinite(fy)):
        hc[H_GPS_HELD] += 1  # no fix: dead reckoning carries the estimate
    elif math.hypot(fx - R[LGX], fy - R[LGY]) > P[P_GPS_GATE] + 1.5 * P[P_SPEED] * R[LGAGE]:
        hc[H_GPS_REJECTED] += 1  # farther than the robot could have driven since the last good fix
    else:
        R[LGX] = fx
        R[LGY] = fy
        R[LGAGE] = 0.0
        R[EX] += P[P_GPS_ALPHA] * (fx - R[EX])
        R[EY] += P[P_GPS_ALPHA] * (fy - R[EY])


@njit(cache=True)
def on_current(R: FloatArray, P: FloatArray, L: FloatArray, hc: IntArray, left: float, right: float) -> None:
    """Driver currents (A): the reading is ``min(left, right)``; added to the leg's current."""
    i = left if left <= right else right
    if not (0.0 <= i <= P[P_CUR_LIMIT]):
        i = R[LCUR]
        hc[H_CURRENT_HELD] += 1
    R[LCUR] = i
    L[L_CUR] += i
    L[L_NCUR] += 1.0


@njit(cache=True)
def on_odom(R: FloatArray, v: float, dt: float) -> None:
    """Wheel odometry: forward speed ``v`` (m/s) over ``dt`` seconds, dead reckoned along the heading in use."""
    odo = v * dt
    R[EX] += odo * math.cos(R[PSIM])
    R[EY] += odo * math.sin(R[PSIM])
