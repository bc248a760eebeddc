"""The paper's waypoint controller ("Environment Mapping"), one call per control tick.

Rotate in place until the bearing error to the target is under ``heading_tol_rad``, then drive
at ``speed_mps`` with a proportional turn capped at ``turn_drive_radps``. When the LiDAR verdict
says blocked, turn in place away from the obstacle's side until clear, then drive straight for
``avoid_drive_s``. A leg ends when the position estimate is within ``reach_m`` of the target
(reached) or after ``timeout_s`` (timeout; the paper's 45 s).
"""

from __future__ import annotations

import math

from numba import njit

from spikenav.robot.arrays import FloatArray
from spikenav.robot.legs import L_OBS, L_REACHED, L_TICKS, clear_leg
from spikenav.robot.params import (
    P_AVOID_TICKS,
    P_HEAD_TOL,
    P_KP,
    P_REACH,
    P_SPEED,
    P_TIMEOUT_TICKS,
    P_W_DRIVE,
    P_W_INPLACE,
)
from spikenav.robot.sensing import wrap
from spikenav.robot.state import ADIR, AVOID, DRIVE, EX, EY, HBLK, HIN, HSIDE, MODE, PSIM, ROTATE, WASBLK, WCMD
from spikenav.robot.status import KERNEL_GOING, KERNEL_REACHED, KERNEL_TIMED_OUT


@njit(cache=True)
def start_leg(R: FloatArray, L: FloatArray) -> None:
    """A new leg: clear the accumulators and any avoidance manoeuvre left from the last one."""
    R[AVOID] = 0.0
    R[WASBLK] = 0.0
    clear_leg(L)


@njit(cache=True)
def control(R: FloatArray, P: FloatArray, L: FloatArray, tx: float, ty: float) -> tuple[float, float]:
    """One control tick toward (tx, ty): the command (v m/s, w rad/s); counts the tick and its obstacle."""
    err = wrap(math.atan2(ty - R[EY], tx - R[EX]) - R[PSIM])
    v = 0.0
    w = 0.0
    if R[HBLK] > 0.5:
        if not R[WASBLK] > 0.5:
            R[ADIR] = -1.0 if R[HSIDE] > 0.0 else 1.0  # turn away from the obstacle's side
        R[WASBLK] = 1.0
        w = R[ADIR] * P[P_W_INPLACE]
    else:
        if R[WASBLK] > 0.5:
            R[AVOID] = float(int(P[P_AVOID_TICKS]))  # clear: commit to a short straight drive past it
            R[WASBLK] = 0.0
        if R[AVOID] > 0:
            R[AVOID] = float(int(R[AVOID]) - 1)
            v = P[P_SPEED]
        else:
            mode = R[MODE]
            if mode == ROTATE and abs(err) < P[P_HEAD_TOL]:
                mode = DRIVE
            elif mode == DRIVE and abs(err) > P[P_HEAD_TOL]:
                mode = ROTATE
            R[MODE] = mode
            if mode == ROTATE:
                w = P[P_W_INPLACE] if err > 0.0 else -P[P_W_INPLACE]
            else:
                v = P[P_SPEED]
                w = min(max(P[P_KP] * err, -P[P_W_DRIVE]), P[P_W_DRIVE])
    R[WCMD] = w
    count_tick(R, L)
    return v, w


@njit(cache=True)
def count_tick(R: FloatArray, L: FloatArray) -> None:
    """Count one control tick of the leg, and its obstacle if one is in view (recordings call this on cmd_vel)."""
    L[L_TICKS] += 1.0
    if R[HIN] > 0.5:
        L[L_OBS] += 1.0


@njit(cache=True)
def leg_status(R: FloatArray, P: FloatArray, L: FloatArray, tx: float, ty: float) -> int:
    """After a tick's motion: REACHED when the estimate is within reach, TIMED_OUT after the timeout's ticks."""
    if math.hypot(tx - R[EX], ty - R[EY]) < P[P_REACH]:
        L[L_REACHED] = 1.0
        return KERNEL_REACHED
    if L[L_TICKS] >= P[P_TIMEOUT_TICKS]:
        return KERNEL_TIMED_OUT
    return KERNEL_GOING
