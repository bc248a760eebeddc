"""The robot behind ROS as a world for :class:`spikenav.learning.agent.Agent`: ``drive(nodes)`` over topics.

Each control tick (10 Hz of robot time) the node uses the messages received so far
(:class:`~spikenav.ros.ros1.pipeline.LivePipeline`, the shared robot), then commands the robot:

* ``--drive cmd_vel``: the shared waypoint controller's (v, w) on ``cmd_vel``;
* ``--drive move_base``: the leg's waypoint as a ``move_base_simple/goal`` (re-sent each tick);
  the ``cmd_vel`` that move_base publishes are the control ticks, as in a recording.

A leg ends reached or timed out (``timeout_s``, 45 s: the target is blocked, as in the paper);
after a timeout the robot drives back to the previous waypoint unmeasured (the paper's
return). The robot does not drive blind: when a sensor it needs (fix, IMU, scan, odometry)
has been silent for over :data:`STALE_S` seconds, or no usable fix came for as long (the
localisation is lost), it stands still and the leg ends as ``SENSOR_LOST``: a sensor outage
says nothing about the waypoint, so the leg teaches nothing (no blocked = 10). It is reported
and, once every sensor publishes again, driven again from where the robot stands. A sensor
silent for over :data:`GIVE_UP_S` stops the run with one line (``--resume`` continues it).
"""

from __future__ import annotations

import heapq
import math
import time

import numpy as np

from spikenav.robot.calibration_drives import add_band_readings, calibration_route
from spikenav.robot.legs import DriveResult
from spikenav.robot.mounting import check_mounting
from spikenav.robot.params import RobotConfig
from spikenav.robot.state import describe_handled
from spikenav.robot.status import LegStatus
from spikenav.robot.streams import K_FIX, K_IMU, K_ODOM, K_POSE, K_SCAN
from spikenav.ros.ros1 import convert
from spikenav.ros.ros1.link import TopicError
from spikenav.ros.ros1.pipeline import LivePipeline
from spikenav.worlds.park.calibration import fit_calibration

#: A needed sensor silent this long (robot seconds) stops the robot.
STALE_S = {K_FIX: 3.0, K_IMU: 1.0, K_SCAN: 1.0, K_ODOM: 1.0}
#: A needed sensor silent this long stops the run.
GIVE_UP_S = 60.0
_ROLE_OF = {K_FIX: "fix", K_IMU: "imu", K_SCAN: "scan", K_ODOM: "odometry"}


class RosWorld:
    """``graph``, ``robot_node``, ``sim_time_s``, ``drive``, ``calibrate``, ``state_dict`` over ROS.

    Parameters
    ----------
    graph : WaypointGraph
        The map's waypoints (with a geodetic origin).
    link : RosLink
        The started rospy plumbing.
    config : RobotConfig
    drive : {"cmd_vel", "move_base"}
    on_event : callable
        One-line notices.
    recorder : callable, optional
        ``recorder(kind, use_ns, item)`` of every input used (``--record-inputs``).
    """

    def __init__(self, graph, link, config: RobotConfig, drive: str = "cmd_vel", on_event=print, recorder=None):
        self.graph, self.link, self.config, self.mode, self.on_event = graph, link, config, drive, on_event
        self.origin = link.topics.origin or graph.origin
        self.pipe = LivePipeline(
            config,
            graph.xy,
            self.origin,
            record=recorder,
            locate=getattr(link, "locate", None),
            imu_upside_down=link.topics.imu_upside_down,
        )
        self.dt_ns = int(round(config.dt_s * 1e9))
        self.mono_ns = 0
        self._clock_ns: int | None = None
        self._commanded: float | None = None  # robot time (s) of the last command
        self.jumps = 0
        self.trial = 0
        self.legs_driven = 0
        self.on_leg = None
        self.estimates = None  # a list when a Foxglove log wants the robot's poses
        self._lost: int | None = None  # the sensor kind whose outage ended the last leg
        self.raw_sink = None  # raw_sink(role, stamp_ns, msg) of each scan and IMU message (Foxglove)
        self._start()

    # ------------------------------------------------------------------ time and messages
    def _advance_clock(self) -> None:
        """Move the node's monotone time with the robot's clock (a backward jump adds nothing)."""
        c = self.link.now_ns()
        if self._clock_ns is None:
            self.mono_ns = c
        else:
            step = c - self._clock_ns
            if step < 0:
                self.jumps += 1
                self.on_event(f"the robot's clock went back {-step / 1e9:.1f} s; counting only forward time")
                step = 0
            self.mono_ns += step
        self._clock_ns = c
        self.pipe.set_clock(c, self.mono_ns)

    def _mark_commanded(self) -> None:
        """Remember the clock this tick answered (not now: it may have moved)."""
        assert self._clock_ns is not None  # every tick first waits for, and so reads, the clock
        self._commanded = self._clock_ns / 1e9

    def _pull(self) -> None:
        self._advance_clock()
        for role, stamp, msg in self.link.drain():
            if role in ("imu", "scan", "fix", "feedback", "odometry", "initialpose"):
                self.pipe.add(role, stamp, msg, self.mono_ns)
                if self.raw_sink is not None and role in ("imu", "scan"):
                    self.raw_sink(role, stamp, msg)
            elif role == "cmd_vel":  # move_base's commands: the control ticks
                self._passive.append((min(stamp + self.pipe.offset_ns, self.mono_ns), msg.linear.x, msg.angular.z))

    def _wait_tick(self) -> None:
        """Block until the robot's clock is a tick past the last command, then take in what arrived."""
        last = self.link.now()
        if self._commanded is not None and last < self._commanded + self.config.dt_s * 0.999:
            last = self.link.wait_until(self._commanded + self.config.dt_s * 0.999, self._commanded)
        self.link.settle(last, self.config.dt_s)  # under sim time: every message due by then
        self._pull()

    def _stale(self) -> int | None:
        """A needed sensor kind silent past its limit, or ``K_FIX`` when no usable fix came for
        as long (None: all fresh). A kind never seen is not stale here: the start checks that
        every sensor publishes.
        """
        for kind, limit in STALE_S.items():
            t = self.pipe.last_use.get(kind)
            if kind == K_FIX and t is not None and self.pipe.last_fix_ok is not None:
                t = self.pipe.last_fix_ok
            if t is not None and self.mono_ns - t > limit * 1e9:
                return kind
        return None

    def _give_up_if_silent(self) -> None:
        for kind in STALE_S:
            t = self.pipe.last_use.get(kind)
            role = _ROLE_OF[kind]
            if t is None:
                if self.link.seen(role) == 0 and time.monotonic() - self._wall0 > self.link.wait_s:
                    raise TopicError(
                        f"no message on {self.link._resolved(role)} ({self.link.topics.type_of(role)}, "
                        f"the {role} topic) within {self.link.wait_s:g} s; check the robot's drivers "
                        "or the --topics map"
                    )
                continue
            if self.mono_ns - t > GIVE_UP_S * 1e9:
                raise TopicError(
                    f"no message on {self.link._resolved(role)} (the {role} topic) for "
                    f"{(self.mono_ns - t) / 1e9:.0f} s of robot time; stopping (continue with --resume)"
                )
        ok = self.pipe.last_fix_ok
        if ok is not None and self.mono_ns - ok > GIVE_UP_S * 1e9:
            raise TopicError(
                f"no usable fix on {self.link._resolved('fix')} for {(self.mono_ns - ok) / 1e9:.0f} s "
                "of robot time (localisation lost); stopping (continue with --resume)"
            )

    # ------------------------------------------------------------------ start
    def _start(self) -> None:
        """Place the estimate: a recent ``initialpose`` (within 1 s), else the first fix facing
        the IMU's heading; messages before it are dropped.
        """
        self._passive: list[tuple[int, float, float]] = []
        self._wall0 = time.monotonic()
        deadline = self._wall0 + self.link.wait_s
        while True:
            self._pull()
            heap = sorted(self.pipe._heap)
            poses = [h for h in heap if h[1] == K_POSE and h[0] >= self.mono_ns - 1_000_000_000]
            if poses:
                t0 = poses[-1][0]
                self.pipe._heap = [h for h in heap if (h[0], h[1]) >= (t0, K_POSE)]
                heapq.heapify(self.pipe._heap)
                self.pipe.run_until(t0, K_POSE + 1)
                break
            fixes = [h for h in heap if h[1] == K_FIX and math.isfinite(self.pipe.locate(h[3])[0])]
            imus = [h for h in heap if h[1] == K_IMU]
            if imus:
                check_mounting(
                    [convert.imu_reading(h[3], self.pipe.upside_down)[0] for h in imus],
                    self.pipe.upside_down,
                    self.link._resolved("imu"),
                    acc_z=[h[3].linear_acceleration.z for h in imus],
                )
            if fixes and imus:
                t0 = fixes[-1][0]
                x, y = self.pipe.locate(fixes[-1][3])
                yaw = convert.imu_reading(imus[-1][3], self.pipe.upside_down)[2]
                self.pipe._heap = [h for h in heap if (h[0], h[1]) > (t0, K_FIX)]
                heapq.heapify(self.pipe._heap)
                self.pipe.place(x, y, yaw, t0)
                break
            if time.monotonic() > deadline:
                raise TopicError(
                    f"no usable GPS fix on {self.link._resolved('fix')} (and no initialpose) "
                    f"within {self.link.wait_s:g} s to start from"
                )
            time.sleep(0.02)
        self._passive = []

    # ------------------------------------------------------------------ what Agent reads
    @property
    def robot_node(self) -> int:
        """The waypoint nearest the robot's estimate."""
        x, y, _ = self.pipe.estimate
        return int(np.argmin(np.hypot(self.graph.xy[:, 0] - x, self.graph.xy[:, 1] - y)))

    @property
    def sim_time_s(self) -> float:
        """Robot seconds counted by the node (forward time only)."""
        return self.mono_ns / 1e9

    def begin_trial(self, trial: int) -> None:
        """Start trial ``trial``.

        Raises
        ------
        TopicError
            If a sensor topic has been silent too long (never seen, or stale for the give-up time) or no fix was usable.
        """
        self.trial = trial
        self._give_up_if_silent()

    # ------------------------------------------------------------------ driving
    def _tick(self, target=None) -> bool:
        """One control tick (toward the active leg's waypoint, or ``target`` when no plan is
        driven); False when the plan ended before the command (no command sent).
        """
        self._wait_tick()
        stale = self._stale()
        t = self.mono_ns
        if self.mode == "move_base":
            for ts, v, w in self._passive:  # at their arrival, in order with the readings
                self.pipe.passive_tick(ts, v, w)
            self._passive = []
            if not self.pipe.run_until(t):
                return False
            goal = self.pipe.target() if self.pipe.active else target
            if goal is not None and stale is None:
                self.link.goal(goal[0], goal[1], self.link.now())
            self._mark_commanded()
        else:
            cmd = self.pipe.tick(t, target, drive=stale is None)
            if cmd is None:
                return False
            self.link.command(*cmd)
            self._mark_commanded()
        if stale is not None and self.pipe.active:
            self._lost = stale
            self.pipe.end_leg(LegStatus.SENSOR_LOST, t)
        if self.estimates is not None:
            self.estimates.append((t, *self.pipe.estimate))
        return True

    def drive(self, nodes) -> DriveResult:
        """Drive ``nodes`` waypoint to waypoint; stop at the first timeout and return to the
        previous waypoint. A leg lost to a sensor outage is driven again once the sensors are back.
        """
        nodes = [int(v) for v in nodes]
        self.link.publish_plan(self.graph, nodes)
        res = DriveResult(start_node=nodes[0], end_node=nodes[0])
        t0 = self.mono_ns
        todo = nodes
        while True:
            self._lost = None
            self.pipe.start_plan(todo)
            while self.pipe.active:
                self._tick()
                self._collect(res)
                self._give_up_if_silent()
            self._collect(res)
            if self._lost is None:
                break
            lost = res.untaught[-1][0]
            self.on_event(
                f"trial {self.trial}: sensor outage ({self._outage_what(self._lost)}) on the leg "
                f"{lost.from_node} -> {lost.node}; the leg teaches nothing and is driven again"
            )
            self._wait_for_sensors()
            todo = todo[todo.index(lost.from_node) :]
        if res.timed_out:
            self._return_to(nodes[nodes.index(res.timeout_node) - 1] if res.timeout_node in nodes[1:] else nodes[0])
        res.end_node = self.robot_node
        res.seconds = (self.mono_ns - t0) / 1e9
        held = describe_handled(res.fault_counts())
        if held:
            self.on_event(f"trial {self.trial}: {held}")
        return res

    def _outage_what(self, kind: int) -> str:
        role = _ROLE_OF[kind]
        t = self.pipe.last_use.get(kind)
        silent = (self.mono_ns - t) / 1e9 if t is not None else float("nan")
        if kind == K_FIX and self.pipe.last_fix_ok is not None and silent <= STALE_S[K_FIX]:
            return (
                f"no usable fix on {self.link._resolved(role)} for "
                f"{(self.mono_ns - self.pipe.last_fix_ok) / 1e9:.1f} s: localisation lost"
            )
        return f"{self.link._resolved(role)} silent for {silent:.1f} s"

    def _wait_for_sensors(self) -> None:
        """Stand still until every needed sensor is fresh again (stops the run after GIVE_UP_S)."""
        while self._stale() is not None:
            self._tick()
            self._give_up_if_silent()
        self.on_event(f"trial {self.trial}: every sensor publishes again; driving on")

    def _collect(self, res: DriveResult) -> None:
        for end in self.pipe.ended:
            res.add_leg(end.reading, end.status)
            self.legs_driven += 1
            if self.on_leg is not None:
                self.on_leg(end)
        self.pipe.ended.clear()

    def _return_to(self, node: int) -> None:
        """Drive back to ``node`` unmeasured (at most one timeout long)."""
        xy = self.graph.xy[node]
        t_end = self.mono_ns + self.config.timeout_s * 1e9
        while self.mono_ns < t_end:
            x, y, _ = self.pipe.estimate
            if math.hypot(xy[0] - x, xy[1] - y) < self.config.reach_m:
                break
            self._tick(xy)  # stands still while a needed sensor is silent

    # ------------------------------------------------------------------ calibration
    def calibrate(self, n_drives: int, rng: np.random.Generator, steps: tuple[int, int] = (3, 5)):
        """Random drives of ``steps`` waypoints from where the robot stands; the calibration bands."""
        cur: list[float] = []
        obs: list[float] = []
        slo: list[float] = []
        for k in range(int(n_drives)):
            self.on_event(f"calibration drive {k + 1}/{n_drives}")
            route = calibration_route(self.graph, self.robot_node, steps, rng)
            add_band_readings(self.drive(route).visits, cur, obs, slo)
        if len(cur) < 2:
            from spikenav.worlds.park.config import WorldError

            raise WorldError("calibration collected fewer than two readings; use more drives")
        return fit_calibration(cur, obs, slo)

    # ------------------------------------------------------------------ checkpoints, rviz
    def state_dict(self) -> dict:
        """What a checkpoint keeps of the robot (informative: the real robot is wherever it is)."""
        x, y, h = self.pipe.estimate
        return {"world": "ros", "robot_node": self.robot_node, "estimate": [x, y, h], "robot_time_s": self.sim_time_s}

    def publish_map(self, model) -> None:
        """Publish ``model``'s learned map on ``learned_map`` (``visualization_msgs/MarkerArray``, for rviz)."""
        self.link.publish_map(model)
