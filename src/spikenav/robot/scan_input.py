"""One LiDAR scan into the robot's state: the hits, the obstacle verdict, or a held verdict when dead.

The step the shared robot (:class:`spikenav.robot.drive.Robot`) and the live ROS pipeline
(:mod:`spikenav.ros.ros1.pipeline`) take for every scan.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from spikenav.robot.arrays import FloatArray, HitArray, IntArray
from spikenav.robot.obstacles import hits_from_ranges, on_scan, on_scan_lost


def take_scan(
    R: FloatArray, P: FloatArray, hc: IntArray, hit: HitArray, ranges: npt.NDArray[np.floating[Any]]
) -> HitArray:
    """Mark the scan's hits and set the verdict in ``R`` (a dead scan: hits cleared, counted in ``hc``).

    Parameters
    ----------
    R, P : numpy.ndarray
        The robot's state and parameter vectors.
    hc : numpy.ndarray
        The handled-event counters.
    hit : numpy.ndarray
        The per-beam hit buffer (int8), reused from scan to scan.
    ranges : numpy.ndarray
        The scan's ranges (float32, m).

    Returns
    -------
    numpy.ndarray
        ``hit``, or a larger zeroed buffer when the scan has more beams: keep it for the next scan.
    """
    if ranges.shape[0] > hit.shape[0]:
        hit = np.zeros(ranges.shape[0], np.int8)
    lo, hi, dead = hits_from_ranges(ranges, P, hit)
    if dead:
        hit[:] = 0
        on_scan_lost(hc)
    else:
        on_scan(R, P, hit, lo, hi)
    return hit
