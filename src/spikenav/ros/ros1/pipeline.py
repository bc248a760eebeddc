"""Live messages through the shared robot, in the order a replay of them takes.

A live node receives messages on many connections, in no guaranteed order. This module puts
them in the order :func:`spikenav.robot.replay.measure` merges a recording — by stamp, and
within one stamp ``imu, scan, fix, cmd, current, odom, pose, plan`` — and calls the same
compiled handlers at the same points (the sensor guards and estimate of
:mod:`spikenav.robot.sensing`, the obstacle verdict of :mod:`spikenav.robot.obstacles`, the
controller's :func:`~spikenav.robot.controller.control` on each control tick, the leg
accumulators), with the same leg rules: a leg starts at its plan or when the previous one is
reached, is reached when the estimate comes within ``reach_m`` (checked after each odometry
message) and times out ``timeout_s`` of stamps after it began. So the readings of a live run
equal those of its recorded inputs replayed (``tests/ros/test_ros_node.py`` checks it).

Stamps. Each message gets a *use stamp* on the node's own monotone clock: its header stamp
shifted by the node's clock offset (which grows by the size of every backward jump of the
robot's clock, so time only moves forward), clamped to no later than now and no earlier than
the last message used (one nanosecond later when the kind order would put it before). A
message arriving late or stamped before a clock jump is therefore used at once rather than
reordered into the past; in an ordinary run the use stamps are the header stamps.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from spikenav.robot.arrays import HitArray
from spikenav.robot.controller import control, count_tick, start_leg
from spikenav.robot.legs import L_REACHED, N_LEG, LegReading
from spikenav.robot.obstacles import on_scan_lost
from spikenav.robot.params import P_REACH, RobotConfig
from spikenav.robot.scan_input import take_scan
from spikenav.robot.sensing import on_current, on_fix, on_imu, on_odom
from spikenav.robot.state import EX, EY, HANDLED_KINDS, N_HANDLED, PSIM, WCMD, new_state, set_pose
from spikenav.robot.status import LegStatus
from spikenav.robot.streams import (
    K_CMD,
    K_CURRENT,
    K_FIX,
    K_IMU,
    K_ODOM,
    K_PLAN,
    K_POSE,
    K_SCAN,
    NO_STAMP,
    PLACED_STAMP,
)
from spikenav.ros.ros1 import convert

#: topic role -> stream kind
ROLE_KIND = {
    "imu": K_IMU,
    "scan": K_SCAN,
    "fix": K_FIX,
    "feedback": K_CURRENT,
    "odometry": K_ODOM,
    "initialpose": K_POSE,
}


@dataclass
class LegEnd:
    """A finished leg: readings and how it ended."""

    reading: LegReading
    status: LegStatus
    t0_ns: int
    t1_ns: int


def _since(t: int, last: int, dt_s: float) -> float:
    """Seconds an IMU or odometry message at ``t`` covers after the last one at ``last``
    (:data:`~spikenav.robot.streams.NO_STAMP`: none yet, 0; ``PLACED_STAMP``: the first after a placement, one tick).
    """
    if last == PLACED_STAMP:
        return float(dt_s)
    return (t - last) / 1e9 if last != NO_STAMP else 0.0


class LivePipeline:
    """The shared robot fed live messages (see the module notes).

    Parameters
    ----------
    config : RobotConfig
    node_xy : (n, 2) array
        Waypoint positions (local east/north metres).
    origin : (lat, lon)
        Geodetic origin of the local frame (fixes are converted with it).
    locate : callable, optional
        ``locate(msg, origin) -> (x, y)`` of a position message (default: the GPS fix at ``origin``).
    record : callable, optional
        ``record(kind, use_ns, msg)`` for every item used, in the order used (``msg`` is the ROS
        message for sensors; for ``cmd`` the (v, w) pair, ``pose`` (x, y, yaw), ``plan`` the nodes).
    """

    def __init__(
        self, config: RobotConfig, node_xy: np.ndarray, origin, record=None, imu_upside_down: bool = False, locate=None
    ):
        self.config = config
        self.upside_down = bool(imu_upside_down)
        self.P = config.vector()
        self.xy = np.ascontiguousarray(node_xy, dtype=np.float64)
        self.origin = origin
        self.record = record
        # position message -> local (x, y): a GPS fix at the origin by default; ROS 2 also gives map-frame poses
        self.locate = lambda msg: (locate or convert.fix_xy)(msg, origin)
        self.R = new_state()
        self.L = np.zeros(N_LEG)
        self.scratch = np.zeros(N_LEG)
        self.hc = np.zeros(N_HANDLED, np.int64)
        self._hit: HitArray = np.zeros(int(config.n_beams), np.int8)
        self.dt_ns = int(round(config.dt_s * 1e9))
        self.timeout_ns = int(round(config.timeout_s * 1e9))
        self.t_imu = NO_STAMP
        self.t_odom = NO_STAMP
        self.scan_seen = False
        self.cursor = (-(2**62), -1)
        self.offset_ns = 0
        self._heap: list = []
        self._seq = 0
        self.last_use: dict[int, int] = {}
        self.last_fix_ok: int | None = None  # use stamp of the last usable (finite) fix
        # the plan being driven
        self.plan: list[int] = []
        self.pos = 0
        self.active = False
        self.t_leg = 0
        self.ended: list[LegEnd] = []
        self.placed = False

    # ------------------------------------------------------------------ stamps
    def set_clock(self, clock_ns: int, mono_ns: int) -> None:
        """The robot's clock reads ``clock_ns`` at the node's monotone time ``mono_ns``."""
        self.offset_ns = int(mono_ns) - int(clock_ns)

    def add(self, role: str, header_ns: int, msg, now_ns: int) -> None:
        """Queue a sensor message (its use stamp is fixed when it is used)."""
        kind = ROLE_KIND[role]
        use = min(int(header_ns) + self.offset_ns, int(now_ns))
        heapq.heappush(self._heap, (use, kind, self._seq, msg))
        self._seq += 1

    def _next_stamp(self, use: int, kind: int) -> int:
        if (use, kind) <= self.cursor:
            use = self.cursor[0] if kind > self.cursor[1] else self.cursor[0] + 1
        self.cursor = (use, kind)
        return use

    # ------------------------------------------------------------------ processing
    def run_until(self, t_ns: int, kind: int = K_CMD) -> bool:
        """Use every queued message that comes before ``(t_ns, kind)``; stop early (False) right
        after the message that ends the plan (its last leg reached or timed out).
        """
        while self._heap and (self._heap[0][0], self._heap[0][1]) < (t_ns, kind):
            use, k, _s, msg = heapq.heappop(self._heap)
            was = self.active
            self._use(self._next_stamp(use, k), k, msg)
            if was and not self.active:
                return False
        return True

    def _use(self, t: int, kind: int, msg) -> None:
        if self.record is not None:
            self.record(kind, t, msg)
        self.last_use[kind] = t
        Lc = self.L if self.active else self.scratch
        if kind == K_IMU:
            roll, pitch, yaw = convert.imu_reading(msg, self.upside_down)
            dt = _since(t, self.t_imu, self.config.dt_s)
            self.t_imu = t
            on_imu(self.R, self.P, Lc, self.hc, dt, pitch, roll, yaw)
        elif kind == K_SCAN:
            self.scan_seen = True
            self._hit = take_scan(self.R, self.P, self.hc, self._hit, convert.scan_ranges(msg))
        elif kind == K_FIX:
            x, y = self.locate(msg)
            if math.isfinite(x) and math.isfinite(y):
                self.last_fix_ok = t
            on_fix(self.R, self.P, self.hc, x, y)
        elif kind == K_CURRENT:
            il, ir = convert.feedback_currents(msg)
            on_current(self.R, self.P, Lc, self.hc, il, ir)
        elif kind == K_ODOM:
            dt = _since(t, self.t_odom, self.config.dt_s)
            self.t_odom = t
            on_odom(self.R, convert.odom_speed(msg), dt)
            self._check_leg(t)
        elif kind == K_POSE:  # initialpose: the robot was put here
            x, y, yaw = convert.pose_reading(msg)
            self._set_pose(x, y, yaw, t)

    def _check_leg(self, t: int) -> None:
        if not self.active:
            return
        tgt = self.plan[self.pos + 1]
        if math.hypot(self.xy[tgt, 0] - self.R[EX], self.xy[tgt, 1] - self.R[EY]) < self.P[P_REACH]:
            self.L[L_REACHED] = 1.0
            self._close(LegStatus.REACHED, t)
            self.pos += 1
            if self.pos + 1 < len(self.plan):
                self.t_leg = t
                start_leg(self.R, self.L)
            else:
                self.active = False
        elif t - self.t_leg >= self.timeout_ns:
            self._close(LegStatus.TIMED_OUT, t)
            self.active = False

    def _close(self, status: LegStatus, t: int) -> None:
        frm, to = self.plan[self.pos], self.plan[self.pos + 1]
        r = LegReading.from_accumulators(to, frm, self.L, self.config.dt_s, seconds=(t - self.t_leg) / 1e9)
        r.faults = {k: int(self.hc[i]) for i, k in enumerate(HANDLED_KINDS)}
        self.hc[:] = 0
        self.ended.append(LegEnd(r, status, self.t_leg, t))

    # ------------------------------------------------------------------ events of the node
    def place(self, x: float, y: float, yaw: float, t_ns: int) -> None:
        """Put the estimate at (x, y, yaw) (the node's start: first fix and heading)."""
        self.run_until(t_ns, K_POSE)
        t = self._next_stamp(int(t_ns), K_POSE)
        yaw = convert.yaw_of(convert.yaw_quat(yaw))  # as a recording reads it back
        if self.record is not None:
            self.record(K_POSE, t, (x, y, yaw))
        self._set_pose(x, y, yaw, t)

    def _set_pose(self, x: float, y: float, yaw: float, t: int) -> None:
        set_pose(self.R, float(x), float(y), float(yaw))
        self.t_imu = PLACED_STAMP
        self.t_odom = PLACED_STAMP
        self.placed = True

    def start_plan(self, nodes) -> None:
        """Drive ``nodes`` (intent) from the last message used on: the first leg starts."""
        t = self._next_stamp(max(self.cursor[0], 0), K_PLAN)
        if self.record is not None:
            self.record(K_PLAN, t, [int(v) for v in nodes])
        if self.active:
            self._close(LegStatus.TIMED_OUT if t - self.t_leg >= self.timeout_ns else LegStatus.ABANDONED, t)
        self.plan = [int(v) for v in nodes]
        self.pos = 0
        self.active = len(self.plan) >= 2
        if self.active:
            self.t_leg = t
            start_leg(self.R, self.L)

    def target(self):
        """(x, y) of the waypoint the active leg drives to (None: no plan being driven)."""
        return self.xy[self.plan[self.pos + 1]] if self.active else None

    def tick(self, t_ns: int, target=None, drive: bool = True):
        """One control tick at ``t_ns``: messages before it are used, then the controller's
        command toward the active leg's waypoint (or ``target`` when no plan is driven) — (0, 0)
        with ``drive`` false — is counted.

        Returns
        -------
        (v, w), or None when the plan ended on the way (no command: the next plan starts there)
        """
        if not self.run_until(t_ns, K_CMD):
            return None
        if self.active:
            target = self.target()
        t = self._next_stamp(int(t_ns), K_CMD)
        Lc = self.L if self.active else self.scratch
        if not self.scan_seen:
            on_scan_lost(self.hc)
        self.scan_seen = False
        if drive and target is not None:
            v, w = control(self.R, self.P, Lc, float(target[0]), float(target[1]))
        else:
            v = w = 0.0
            self.R[WCMD] = 0.0
            count_tick(self.R, Lc)
        if self.record is not None:
            self.record(K_CMD, t, (v, w))
        return v, w

    def passive_tick(self, t_ns: int, v: float, w: float) -> None:
        """A control tick seen as a ``cmd_vel`` message (move_base drives): counted, as a recording."""
        self.run_until(t_ns, K_CMD)
        t = self._next_stamp(int(t_ns), K_CMD)
        if self.record is not None:
            self.record(K_CMD, t, (v, w))
        Lc = self.L if self.active else self.scratch
        self.R[WCMD] = float(w)
        if not self.scan_seen:
            on_scan_lost(self.hc)
        self.scan_seen = False
        count_tick(self.R, Lc)

    def end_leg(self, status: LegStatus, t_ns: int) -> None:
        """End the active leg now with ``status`` (a sensor outage); the plan stops there."""
        if self.active:
            self._close(status, max(int(t_ns), self.t_leg))
            self.active = False

    @property
    def estimate(self) -> tuple[float, float, float]:
        """The current pose estimate ``(x, y, heading)`` (metres, radians)."""
        return float(self.R[EX]), float(self.R[EY]), float(self.R[PSIM])
