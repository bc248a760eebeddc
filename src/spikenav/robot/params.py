"""The robot's settings: controller gains, sensor guards, leg rules, LiDAR geometry.

:class:`RobotConfig` is what every world and every recording shares: the simulated park builds
it from its :class:`~spikenav.worlds.WorldConfig` (:meth:`RobotConfig.from_world_config`), a bag
from its TOML mapping. The compiled kernels read it as a float vector (:meth:`RobotConfig.vector`,
indices ``R_*`` below).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from spikenav._util.numbers import is_finite_number
from spikenav.core.errors import SpikenavError
from spikenav.robot.arrays import FloatArray


class RobotConfigError(SpikenavError, ValueError):
    """A robot setting is unknown or out of range."""


# ---- parameter vector indices (RobotConfig.vector)
(
    P_DT,
    P_SPEED,
    P_W_DRIVE,
    P_W_INPLACE,
    P_KP,
    P_HEAD_TOL,
    P_REACH,
    P_TIMEOUT_TICKS,
    P_AVOID_TICKS,
    P_GPS_ALPHA,
    P_GPS_GATE,
    P_TILT_LIMIT,
    P_HEAD_GATE,
    P_CUR_LIMIT,
    P_MIN_RUN,
    P_WIN_LO,
    P_WIN_HI,
    P_N_BEAMS,
    P_TIMEOUT_S,
    P_SCAN_LO,
    P_SCAN_HI,
) = range(21)
N_RPARAMS = 21


@dataclass(frozen=True)
class RobotConfig:
    """Settings of the waypoint controller and the measurement pipeline.

    Attributes
    ----------
    dt_s : float
        Control period (the simulated robot's tick; recordings use their own stamps).
    speed_mps, turn_drive_radps, turn_inplace_radps, heading_gain, heading_tol_rad : float
        The paper's controller: rotate in place at ``turn_inplace_radps`` until the bearing
        error is under ``heading_tol_rad``, then drive at ``speed_mps`` with a proportional turn
        (gain ``heading_gain``) capped at ``turn_drive_radps``.
    reach_m, timeout_s : float
        A waypoint is reached when the position estimate is within ``reach_m``; a leg not
        reached within ``timeout_s`` is a timeout.
    avoid_drive_s : float
        After a blockage clears, drive straight this long.
    gps_filter_alpha, gps_gate_m : float
        Weight of a fix in the position estimate; a fix farther than ``gps_gate_m + 1.5 *
        speed * seconds since the last good fix`` from that fix is rejected.
    imu_tilt_limit_rad, imu_heading_gate_rad, current_limit_A : float
        Readings beyond these are held (the last good value is used).
    obstacle_min_run : int
        Consecutive LiDAR hits that make an obstacle.
    window_lo, window_hi : int
        Beam indices (inclusive) of the front window in which a run means "blocked".
    n_beams : int
        Beams per scan.
    scan_min_m, scan_max_m : float
        A beam is a hit when ``scan_min_m < range < scan_max_m`` (recordings; the simulator
        hands the hits over directly).

    Raises
    ------
    RobotConfigError
        A setting that is not a finite number, out of range, or unknown (:meth:`from_dict`).

    Examples
    --------
    >>> from spikenav.robot import RobotConfig
    >>> config = RobotConfig.from_dict({"reach_m": 1.2})
    >>> config.reach_m, config.timeout_ticks
    (1.2, 450)
    >>> RobotConfig(speed_mps=0)
    Traceback (most recent call last):
    ...
    spikenav.robot.params.RobotConfigError: robot setting speed_mps must be positive, got 0
    """

    dt_s: float = 0.1
    speed_mps: float = 0.5
    turn_drive_radps: float = 0.75
    turn_inplace_radps: float = 0.5
    heading_gain: float = 3.0
    heading_tol_rad: float = math.pi / 12
    reach_m: float = 0.9
    timeout_s: float = 45.0
    avoid_drive_s: float = 2.0
    gps_filter_alpha: float = 0.2
    gps_gate_m: float = 2.0
    imu_tilt_limit_rad: float = 0.7
    imu_heading_gate_rad: float = 0.3
    current_limit_A: float = 12.0
    obstacle_min_run: int = 5
    window_lo: int = 210
    window_hi: int = 330
    n_beams: int = 541
    scan_min_m: float = 0.05
    scan_max_m: float = 2.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not is_finite_number(v):
                raise RobotConfigError(f"robot setting {f.name} must be a finite number, got {v!r}")
        for name in (
            "dt_s",
            "speed_mps",
            "turn_drive_radps",
            "turn_inplace_radps",
            "reach_m",
            "timeout_s",
            "gps_gate_m",
            "imu_tilt_limit_rad",
            "imu_heading_gate_rad",
            "current_limit_A",
            "scan_max_m",
        ):
            if not getattr(self, name) > 0:
                raise RobotConfigError(f"robot setting {name} must be positive, got {getattr(self, name)!r}")
        if not 0 < self.gps_filter_alpha <= 1:
            raise RobotConfigError(f"gps_filter_alpha must be in (0, 1], got {self.gps_filter_alpha!r}")
        if not (int(self.obstacle_min_run) >= 1 and int(self.n_beams) >= 1):
            raise RobotConfigError("obstacle_min_run and n_beams must be at least 1")
        if not 0 <= int(self.window_lo) <= int(self.window_hi) < int(self.n_beams):
            raise RobotConfigError(
                f"the front window [{self.window_lo}, {self.window_hi}] must lie in the {self.n_beams} beams"
            )
        if not self.scan_min_m < self.scan_max_m:
            raise RobotConfigError("scan_min_m must be below scan_max_m")

    @classmethod
    def from_world_config(cls, c: Any) -> RobotConfig:
        """The robot of a simulated world (its controller, guards and LiDAR geometry)."""
        step = math.radians(c.lidar_step_deg)
        fov_min = -math.radians(c.lidar_fov_deg) / 2
        win = math.radians(c.front_window_deg)
        return cls(
            dt_s=c.dt_s,
            speed_mps=c.speed_mps,
            turn_drive_radps=c.turn_drive_radps,
            turn_inplace_radps=c.turn_inplace_radps,
            heading_gain=c.heading_gain,
            heading_tol_rad=c.heading_tol_rad,
            reach_m=c.reach_m,
            timeout_s=c.timeout_s,
            avoid_drive_s=c.avoid_drive_s,
            gps_filter_alpha=c.gps_filter_alpha,
            gps_gate_m=c.gps_gate_m,
            imu_tilt_limit_rad=c.imu_tilt_limit_rad,
            imu_heading_gate_rad=c.imu_heading_gate_rad,
            current_limit_A=c.current_limit_A,
            obstacle_min_run=int(c.obstacle_min_run),
            window_lo=int(math.ceil((-win - fov_min) / step - 1e-9)),
            window_hi=int(math.floor((win - fov_min) / step + 1e-9)),
            n_beams=int(round(c.lidar_fov_deg / c.lidar_step_deg)) + 1,
            scan_max_m=c.obstacle_range_m,
        )

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> RobotConfig:
        """Settings from a dict (e.g. a TOML table); unknown names raise :class:`RobotConfigError`."""
        d = dict(d or {})
        known = {f.name: f for f in fields(cls)}
        for k in d:
            if k not in known:
                raise RobotConfigError(f"unknown robot setting {k!r}; known: {', '.join(sorted(known))}")
        return cls(**d)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return asdict(self)

    @property
    def timeout_ticks(self) -> int:
        """Control ticks in a timeout (the simulated robot counts ticks)."""
        return int(round(self.timeout_s / self.dt_s))

    def vector(self) -> FloatArray:
        """The parameter vector the kernels read (indices ``P_*``)."""
        P = np.zeros(N_RPARAMS)
        P[P_DT], P[P_SPEED], P[P_W_DRIVE], P[P_W_INPLACE] = (
            self.dt_s,
            self.speed_mps,
            self.turn_drive_radps,
            self.turn_inplace_radps,
        )
        P[P_KP], P[P_HEAD_TOL], P[P_REACH] = self.heading_gain, self.heading_tol_rad, self.reach_m
        P[P_TIMEOUT_TICKS] = self.timeout_ticks
        P[P_TIMEOUT_S] = self.timeout_s
        P[P_AVOID_TICKS] = int(round(self.avoid_drive_s / self.dt_s))
        P[P_GPS_ALPHA], P[P_GPS_GATE] = self.gps_filter_alpha, self.gps_gate_m
        P[P_TILT_LIMIT], P[P_HEAD_GATE], P[P_CUR_LIMIT] = (
            self.imu_tilt_limit_rad,
            self.imu_heading_gate_rad,
            self.current_limit_A,
        )
        P[P_MIN_RUN], P[P_WIN_LO], P[P_WIN_HI], P[P_N_BEAMS] = (
            self.obstacle_min_run,
            self.window_lo,
            self.window_hi,
            self.n_beams,
        )
        P[P_SCAN_LO], P[P_SCAN_HI] = self.scan_min_m, self.scan_max_m
        return P
