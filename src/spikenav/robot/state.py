"""The robot's memory as one float vector, and the counters of readings it handled.

Indices of the state vector ``R`` (one per robot; :func:`new_state`):

* position estimate ``EX, EY`` (local east/north metres), the heading reading in use ``PSIM``
  and the guarded tilt readings of the last IMU message ``PM`` (pitch, nose up) and ``RM`` (roll);
* controller: ``MODE`` (rotate / drive), ``AVOID`` (ticks of straight driving left after a
  blockage), ``ADIR`` (turn direction while blocked), ``WASBLK``;
* memory for bad readings: the last accepted fix ``LGX, LGY`` and its age ``LGAGE``, the last
  heading reading ``HPREV`` and turn command ``WCMD`` (the gyro prediction), the last good tilt
  ``LPITCH, LROLL`` and current ``LCUR``, the last good scan's verdict ``HIN`` (obstacle in
  view), ``HBLK`` (blocked), ``HSIDE`` (which side).

Counters of handled readings (vector ``hc``, :data:`HANDLED_KINDS`): a fix dropped (non-finite)
or rejected (jump), an IMU or current reading held, a scan held (missing or all zero); an IMU
reading held is counted again by why (``imu_tilt_held``: roll or pitch beyond the tilt limit,
``imu_heading_held``: heading off the gyro prediction), so no reading is dropped unexplained.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from spikenav.robot.arrays import FloatArray

EX, EY, PSIM, PM, RM, MODE, AVOID, ADIR, WASBLK, LGX, LGY, LGAGE, HPREV, WCMD, LPITCH, LROLL, LCUR, HIN, HBLK, HSIDE = (
    range(20)
)
N_RSTATE = 20
ROTATE, DRIVE = 0.0, 1.0

#: What the robot did about bad readings, in the order of the ``hc`` counters.
HANDLED_KINDS = (
    "gps_held",
    "gps_rejected",
    "imu_held",
    "lidar_held",
    "current_held",
    "imu_tilt_held",
    "imu_heading_held",
)
H_GPS_HELD, H_GPS_REJECTED, H_IMU_HELD, H_LIDAR_HELD, H_CURRENT_HELD, H_IMU_TILT_HELD, H_IMU_HEADING_HELD = range(7)
N_HANDLED = 7


def new_state() -> FloatArray:
    """A zeroed robot state (estimate at the origin, rotate mode, empty memory)."""
    return np.zeros(N_RSTATE)


@njit(cache=True)
def set_pose(R: FloatArray, ex: float, ey: float, heading: float) -> None:
    """Put the robot's estimate at (ex, ey) facing ``heading`` (a reset, a carry, ROS ``initialpose``).

    The reading memory restarts from this pose (last good fix here, age 0, no turn command) and
    the controller restarts in rotate mode; the held tilt, current and scan verdict are kept.
    """
    R[EX] = ex
    R[EY] = ey
    R[MODE] = ROTATE
    R[AVOID] = 0.0
    R[WASBLK] = 0.0
    R[LGX] = ex
    R[LGY] = ey
    R[LGAGE] = 0.0
    R[HPREV] = heading
    R[WCMD] = 0.0


@njit(cache=True)
def restart_memory(R: FloatArray, heading: float) -> None:
    """Restart only the reading memory from the current estimate (old states without one)."""
    R[LGX] = R[EX]
    R[LGY] = R[EY]
    R[LGAGE] = 0.0
    R[HPREV] = heading
    R[WCMD] = 0.0


#: Why each counted reading was held, dropped or rejected (for notes and notices).
HANDLED_WHY = {
    "gps_held": "fixes dropped (no fix: NaN or status no-fix)",
    "gps_rejected": "fixes rejected (farther than the robot could have driven)",
    "imu_tilt_held": "IMU readings held (roll or pitch beyond the tilt limit)",
    "imu_heading_held": "IMU readings held (heading off the gyro prediction)",
    "lidar_held": "scans held (missing or all zero)",
    "current_held": "current readings held (outside [0, limit])",
}


def describe_handled(counts: Mapping[str, int]) -> str | None:
    """One line of what was held or rejected and why (None: nothing was), from summed counters."""
    parts = [f"{int(counts[k])} {why}" for k, why in HANDLED_WHY.items() if counts.get(k)]
    return "readings not used as read: " + "; ".join(parts) if parts else None
