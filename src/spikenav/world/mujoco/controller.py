"""Messages -> readings -> commands: the waypoint controller and per-leg measures on messages.

This is the paper's controller and measurement rule as the park world runs them
(:func:`spikenav.world.kernels.run_leg`), fed from timestamped messages instead of the
kinematic state: rotate in place until the bearing error is under ``heading_tol_rad``, then
drive with a proportional turn; a run of ``obstacle_min_run`` LiDAR returns under
``obstacle_range_m`` inside the front window means blocked (turn away in place until clear,
then drive straight ``avoid_drive_s``). The position estimate blends GPS fixes into wheel
odometry with the IMU heading. Per leg: mean of the lower side's current, ticks with an
obstacle in view, mean ``|pitch| + |roll|``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .sensors import DriveFeedback, Imu, LaserScan, NavSatFix, quat_to_rpy


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class LegMeasures:
    """Sums over one leg's ticks."""

    ticks: int = 0
    current_sum: float = 0.0
    obstacle_ticks: int = 0
    slope_sum: float = 0.0


class WaypointController:
    """Drives toward one waypoint at a time from the robot's messages.

    Parameters
    ----------
    config : spikenav.world.WorldConfig
    wheel_radius_m : float
    """

    def __init__(self, config, wheel_radius_m: float):
        c = config
        self.c = c
        self.r = float(wheel_radius_m)
        self.win = math.radians(c.front_window_deg)
        self.avoid_ticks = int(round(c.avoid_drive_s / c.dt_s))
        self.reset(0.0, 0.0)

    def reset(self, ex: float, ey: float) -> None:
        """Start from a position estimate (after a reset or a carry)."""
        self.ex, self.ey = float(ex), float(ey)
        self.heading = 0.0
        self.rotate = True
        self.avoid = 0
        self.adir = 1.0
        self.was_blocked = False
        self.in_view = self.blocked = False
        self.side = 0.0
        self.slope = 0.0
        self.current = 0.0
        self.v_odo = 0.0

    def start_leg(self, tx: float, ty: float) -> LegMeasures:
        """Aim at (tx, ty); returns the measures this leg accumulates into."""
        self.tx, self.ty = float(tx), float(ty)
        self.avoid = 0
        self.was_blocked = False
        self.leg = LegMeasures()
        return self.leg

    # ------------------------------------------------------------------ readings
    def on_imu(self, msg: Imu) -> None:
        roll, pitch, yaw = quat_to_rpy(msg.orientation)
        self.heading = yaw
        self.slope = abs(pitch) + abs(roll)

    def on_feedback(self, msg: DriveFeedback) -> None:
        self.current = min(msg.current_A)  # the robot uses the lower side
        self.v_odo = 0.5 * (msg.measured_velocity[0] + msg.measured_velocity[1]) * self.r

    def on_gps(self, msg: NavSatFix) -> None:
        if math.isfinite(msg.east_m) and math.isfinite(msg.north_m):
            a = self.c.gps_filter_alpha
            self.ex += a * (msg.east_m - self.ex)
            self.ey += a * (msg.north_m - self.ey)

    def on_scan(self, msg: LaserScan) -> None:
        self.in_view, self.blocked, self.side = _scan_verdict(np.asarray(msg.ranges, dtype=np.float64), msg.angle_min,
                                                              msg.angle_increment, self.c.obstacle_range_m, self.win,
                                                              int(self.c.obstacle_min_run))

    # ------------------------------------------------------------------ control
    def step(self, dt: float) -> tuple[float, float]:
        """Dead-reckon ``dt``, record this tick's measures, return the (v, w) command."""
        c = self.c
        self.ex += self.v_odo * dt * math.cos(self.heading)
        self.ey += self.v_odo * dt * math.sin(self.heading)
        leg = self.leg
        leg.ticks += 1
        leg.current_sum += self.current
        leg.obstacle_ticks += int(self.in_view)
        leg.slope_sum += self.slope
        err = _wrap(math.atan2(self.ty - self.ey, self.tx - self.ex) - self.heading)
        v = w = 0.0
        if self.blocked:
            if not self.was_blocked:
                self.adir = -1.0 if self.side > 0.0 else 1.0  # turn away from the obstacle's side
            self.was_blocked = True
            w = self.adir * c.turn_inplace_radps
        else:
            if self.was_blocked:
                self.avoid = self.avoid_ticks
                self.was_blocked = False
            if self.avoid > 0:
                self.avoid -= 1
                v = c.speed_mps
            else:
                if self.rotate and abs(err) < c.heading_tol_rad:
                    self.rotate = False
                elif not self.rotate and abs(err) > c.heading_tol_rad:
                    self.rotate = True
                if self.rotate:
                    w = c.turn_inplace_radps if err > 0.0 else -c.turn_inplace_radps
                else:
                    v = c.speed_mps
                    w = min(max(c.heading_gain * err, -c.turn_drive_radps), c.turn_drive_radps)
        return v, w

    def reached(self) -> bool:
        """The position estimate is within ``reach_m`` of the waypoint."""
        return math.hypot(self.tx - self.ex, self.ty - self.ey) < self.c.reach_m


@njit(cache=True)
def _scan_verdict(ranges, angle_min, angle_inc, near_m, window, min_run):
    """(obstacle in view, blocked ahead, side): runs of ``min_run`` returns under ``near_m``,
    anywhere / inside +/- ``window``; ``side`` sums the bearings of the returns ahead (> 0: left)."""
    run = 0
    wrun = 0
    in_view = False
    blocked = False
    side = 0.0
    for i in range(ranges.shape[0]):
        a = angle_min + i * angle_inc
        if ranges[i] < near_m:
            run += 1
            if run >= min_run:
                in_view = True
            if abs(a) <= window + 1e-9:
                wrun += 1
                side += a
                if wrun >= min_run:
                    blocked = True
            else:
                wrun = 0
        else:
            run = 0
            wrun = 0
    return in_view, blocked, side if blocked else 0.0
