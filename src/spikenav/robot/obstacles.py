"""LiDAR scans to an obstacle verdict: in view, blocked, and on which side.

A scan is a row of beam hits (a beam is a hit when its range is within the obstacle band,
:func:`hits_from_ranges`). A run of ``obstacle_min_run`` consecutive hits anywhere is an obstacle
*in view* (the obstacle cost counts those ticks); a run that long inside the front window means
*blocked* (the controller turns away from the side the hits lie on). A missing or all-zero scan
is no reading: the last scan's verdict is held.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.robot.arrays import FloatArray, HitArray, IntArray
from spikenav.robot.params import P_MIN_RUN, P_SCAN_HI, P_SCAN_LO, P_WIN_HI, P_WIN_LO
from spikenav.robot.state import H_LIDAR_HELD, HBLK, HIN, HSIDE


@njit(cache=True)
def runs(hit: HitArray, lo: int, hi: int, P: FloatArray) -> tuple[bool, bool, float]:
    """(in_view, blocked, side) from the beam hits ``hit[lo..hi]``; resets those hits on the way."""
    min_run = int(P[P_MIN_RUN])
    wlo = int(P[P_WIN_LO])
    whi = int(P[P_WIN_HI])
    centre = 0.5 * (wlo + whi)
    run = 0
    wrun = 0
    in_view = False
    blocked = False
    side = 0.0
    for i in range(lo, hi + 1):
        if hit[i]:
            run += 1
            if run >= min_run:
                in_view = True
            if wlo <= i <= whi:
                wrun += 1
                side += i - centre
                if wrun >= min_run:
                    blocked = True
            else:
                wrun = 0
            hit[i] = 0
        else:
            run = 0
            wrun = 0
    return in_view, blocked, side


@njit(cache=True)
def on_scan(R: FloatArray, P: FloatArray, hit: HitArray, lo: int, hi: int) -> None:
    """A scan's hits (beams ``lo..hi`` may be set; ``lo > hi``: none): the verdict the robot uses now."""
    in_view = False
    blocked = False
    side = 0.0
    if hi >= lo:
        in_view, blocked, side = runs(hit, lo, hi, P)
    R[HIN] = 1.0 if in_view else 0.0
    R[HBLK] = 1.0 if blocked else 0.0
    R[HSIDE] = side


@njit(cache=True)
def on_scan_lost(hc: IntArray) -> None:
    """No usable scan this tick (missing, or every range 0): the last verdict stays in use."""
    hc[H_LIDAR_HELD] += 1


@njit(cache=True)
def hits_from_ranges(ranges: npt.NDArray[np.floating[Any]], P: FloatArray, hit: HitArray) -> tuple[int, int, bool]:
    """Mark ``hit[i]`` for beams with ``scan_min_m < range < scan_max_m``.

    Returns
    -------
    (lo, hi, dead)
        First and last hit beam (``lo > hi``: none) and whether the scan is dead (every range
        0 or non-finite: the driver's "no return" everywhere, so no reading).
    """
    n = min(ranges.shape[0], hit.shape[0])
    lo = n
    hi = -1
    alive = False
    rlo = P[P_SCAN_LO]
    rhi = P[P_SCAN_HI]
    for i in range(n):
        r = ranges[i]
        if r != 0.0 and r == r:
            alive = True
        if rlo < r < rhi:
            hit[i] = 1
            if i < lo:
                lo = i
            hi = i
    return lo, hi, not alive
