"""The robot as a Python object, for worlds that step in Python (MuJoCo, a live ROS node).

The simulated park runs the robot inside its compiled leg kernel for speed; a world that
produces one reading at a time calls the same compiled handlers through :class:`Robot`, and
:func:`drive_path` is the whole waypoint-to-waypoint loop over a :class:`TickWorld`::

    robot = Robot(RobotConfig(...))
    robot.place(x, y, heading)                  # initial estimate (or a carry)
    result = drive_path(world, robot, nodes, node_xy)

A world only has to implement :class:`TickWorld`: ``sense()`` returns this tick's readings
(any of them may be missing), ``act(v, w)`` applies the command for one control period and
returns the driver currents and the wheel speed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from spikenav.robot.arrays import FloatArray, HitArray
from spikenav.robot.controller import control, leg_status, start_leg
from spikenav.robot.legs import N_LEG, DriveResult, LegReading
from spikenav.robot.obstacles import on_scan_lost
from spikenav.robot.params import RobotConfig
from spikenav.robot.scan_input import take_scan
from spikenav.robot.sensing import on_current, on_fix, on_imu, on_odom
from spikenav.robot.state import EX, EY, HANDLED_KINDS, N_HANDLED, PSIM, new_state, set_pose
from spikenav.robot.status import LegStatus


@dataclass
class Readings:
    """One tick's sensor readings in robot units (None: no message this tick).

    ``imu`` = (roll, pitch, yaw) radians (pitch nose up, yaw CCW from east); ``ranges`` = LiDAR
    ranges (metres, 0/NaN no return); ``fix`` = (x, y) local east/north metres (NaN: no fix).
    """

    imu: tuple[float, float, float] | None = None
    ranges: npt.NDArray[np.floating[Any]] | None = None
    fix: tuple[float, float] | None = None


class TickWorld(Protocol):
    """What a world provides to :func:`drive_path`."""

    def sense(self) -> Readings:
        """Read the sensors once for this tick."""

    def act(self, v: float, w: float) -> tuple[float, float, float]:
        """Apply (v m/s, w rad/s) for one control period; return (left A, right A, wheel speed m/s)."""


class Robot:
    """The shared robot's state with Python-callable handlers (each one compiled call).

    Parameters
    ----------
    config : RobotConfig
    """

    def __init__(self, config: RobotConfig | None = None):
        self.config = config or RobotConfig()
        self.P = self.config.vector()
        self.R = new_state()
        self.L = np.zeros(N_LEG)
        self.hc = np.zeros(N_HANDLED, np.int64)
        self._hit: HitArray = np.zeros(int(self.config.n_beams), np.int8)

    # -- state
    def place(self, x: float, y: float, heading: float) -> None:
        """Reset the estimate to (x, y, heading): a start, a carry, ROS ``initialpose``."""
        set_pose(self.R, float(x), float(y), float(heading))

    @property
    def estimate(self) -> tuple[float, float, float]:
        """(x, y, heading) the robot believes."""
        return float(self.R[EX]), float(self.R[EY]), float(self.R[PSIM])

    # -- readings (dt: seconds since the previous reading of the same kind)
    def imu(self, roll: float, pitch: float, yaw: float, dt: float) -> None:
        """Take an IMU reading (attitude in radians, ``dt`` seconds since the last one)."""
        on_imu(self.R, self.P, self.L, self.hc, float(dt), float(pitch), float(roll), float(yaw))

    def scan(self, ranges: npt.ArrayLike | None) -> None:
        """A LiDAR scan (None or all zero: no reading, the last verdict is held)."""
        if ranges is None:
            on_scan_lost(self.hc)
            return
        self._hit = take_scan(self.R, self.P, self.hc, self._hit, np.ascontiguousarray(ranges, dtype=np.float32))

    def fix(self, x: float, y: float) -> None:
        """Take a GPS fix at ``(x, y)`` in metres."""
        on_fix(self.R, self.P, self.hc, float(x), float(y))

    def currents(self, left: float, right: float) -> None:
        """Take the left and right motor currents (A)."""
        on_current(self.R, self.P, self.L, self.hc, float(left), float(right))

    def odometry(self, v: float, dt: float) -> None:
        """Take a wheel-odometry speed ``v`` (m/s) over ``dt`` seconds."""
        on_odom(self.R, float(v), float(dt))

    # -- control
    def start_leg(self) -> None:
        """Begin a leg: accumulators cleared."""
        start_leg(self.R, self.L)
        self.hc[:] = 0

    def command(self, tx: float, ty: float) -> tuple[float, float]:
        """One control tick toward (tx, ty): (v, w)."""
        return control(self.R, self.P, self.L, float(tx), float(ty))

    def status(self, tx: float, ty: float) -> LegStatus:
        """Going, reached or timed out (after this tick's odometry)."""
        return LegStatus(leg_status(self.R, self.P, self.L, float(tx), float(ty)))

    def reading(self, node: int, from_node: int) -> LegReading:
        """The finished leg's readings."""
        r = LegReading.from_accumulators(node, from_node, self.L, self.config.dt_s)
        r.faults = {k: int(self.hc[i]) for i, k in enumerate(HANDLED_KINDS)}
        return r


def drive_path(world: TickWorld, robot: Robot, nodes: Sequence[int], node_xy: FloatArray) -> DriveResult:
    """Drive ``nodes`` waypoint to waypoint in a :class:`TickWorld`; stop at the first timeout.

    Each tick: IMU, scan and fix from ``world.sense()``, the controller's command into
    ``world.act``, then the currents and the wheel odometry; the same order as the park.

    Returns
    -------
    DriveResult
        ``end_node`` is the last waypoint reached (the world decides where the robot is after
        a timeout; the park carries it back).
    """
    dt = robot.config.dt_s
    res = DriveResult(start_node=int(nodes[0]), end_node=int(nodes[0]))
    for a, b in zip(nodes[:-1], nodes[1:]):
        tx, ty = float(node_xy[b][0]), float(node_xy[b][1])
        robot.start_leg()
        status = LegStatus.GOING
        while status == LegStatus.GOING:
            r = world.sense()
            if r.imu is not None:
                robot.imu(*r.imu, dt=dt)
            robot.scan(r.ranges)
            if r.fix is not None:
                robot.fix(*r.fix)
            v, w = robot.command(tx, ty)
            il, ir, wheel = world.act(v, w)
            robot.currents(il, ir)
            robot.odometry(wheel, dt)
            status = robot.status(tx, ty)
        reading = robot.reading(b, a)
        res.visits.append(reading)
        res.seconds += reading.seconds
        if status != LegStatus.REACHED:
            res.timed_out, res.timeout_node = True, int(b)
            break
        res.end_node = int(b)
    return res
