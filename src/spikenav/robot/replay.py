"""Recorded drives through the shared robot: message streams in, per-leg readings out.

:func:`measure` merges the typed streams (:mod:`spikenav.robot.streams`) by stamp, in the compiled
loop of :mod:`.replay_kernel`, and calls the same compiled handlers the simulated park calls tick
by tick: the sensor guards and the position estimate (:mod:`.sensing`), the obstacle verdict
(:mod:`.obstacles`) and the leg accumulators.
What a recording lacks is the controller's decision of when a leg ends; it is rebuilt here:

* **with intent** (plans): each plan's legs are driven in order; a leg ends when the estimate
  comes within ``reach_m`` of its waypoint (checked after each odometry message, or each fix
  when there is no odometry), or times out ``timeout_s`` after it began (blocked); a new plan
  abandons the rest of the previous one (a leg abandoned before its timeout is dropped);
* **without intent**: a leg ends whenever the estimate comes within ``reach_m`` of a waypoint
  other than the last one reached; only reached waypoints count.

A ``pose`` message (a reset, a carry, ``initialpose``) restarts the estimate and the robot's
clocks: the next IMU and odometry messages count one control period (``dt_s``) after it, as the
simulated robot does after being placed. A recording without one is placed by its first fix
(heading: the IMU's); an IMU reading before that, or after a gap of over a second, is taken as
the heading without the gyro check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spikenav.robot.arrays import FloatArray, IntArray
from spikenav.robot.legs import N_LEG, LegReading
from spikenav.robot.mounting import check_mounting
from spikenav.robot.params import RobotConfig
from spikenav.robot.replay_kernel import C_FROM, C_STATUS, C_TO, C_TRIAL, N_LCOL, measure_kernel
from spikenav.robot.state import new_state
from spikenav.robot.status import LegStatus
from spikenav.robot.streams import NO_STAMP, Streams


@dataclass
class MeasuredLeg:
    """One leg of a recording: the readings and where it belongs."""

    trial: int
    status: LegStatus
    t0_ns: int
    t1_ns: int
    reading: LegReading
    handled: dict[str, int]


class ReplayState:
    """The robot's memory between calls of :func:`measure` on consecutive pieces of one drive."""

    def __init__(self) -> None:
        self.R = new_state()
        self.clk = np.array([NO_STAMP, NO_STAMP, 0, 0], np.int64)  # last IMU, last odometry, scan seen, placed


def _run_kernel(
    s: Streams,
    P: FloatArray,
    xy: FloatArray,
    intent: bool,
    ranges: npt.NDArray[np.float32],
    out: FloatArray,
    ts: IntArray,
    state: ReplayState,
) -> int:
    """:func:`.replay_kernel.measure_kernel` on the streams' columns; the number of legs it wrote."""
    return measure_kernel(
        P,
        xy,
        intent,
        s.imu.t,
        s.imu.roll,
        s.imu.pitch,
        s.imu.yaw,
        s.scan.t,
        ranges,
        s.fix.t,
        s.fix.x,
        s.fix.y,
        s.cmd.t,
        s.cmd.v,
        s.cmd.w,
        s.current.t,
        s.current.left,
        s.current.right,
        s.odom.t,
        s.odom.v,
        s.pose.t,
        s.pose.x,
        s.pose.y,
        s.pose.yaw,
        s.plan.t,
        s.plan.offsets,
        s.plan.nodes,
        out,
        ts,
        state.R,
        state.clk,
    )


def _legs_of(out: FloatArray, ts: IntArray, n: int, config: RobotConfig) -> list[MeasuredLeg]:
    """The kernel's first ``n`` rows of legs as :class:`MeasuredLeg`."""
    from spikenav.robot.state import HANDLED_KINDS

    legs = []
    for k in range(n):
        row = out[k]
        L = row[4 : 4 + N_LEG]
        secs = (int(ts[k, 1]) - int(ts[k, 0])) / 1e9
        reading = LegReading.from_accumulators(int(row[C_TO]), int(row[C_FROM]), L, config.dt_s, seconds=secs)
        handled = {name: int(row[4 + N_LEG + j]) for j, name in enumerate(HANDLED_KINDS)}
        reading.faults = handled
        legs.append(
            MeasuredLeg(
                int(row[C_TRIAL]), LegStatus(int(row[C_STATUS])), int(ts[k, 0]), int(ts[k, 1]), reading, handled
            )
        )
    return legs


def measure(
    streams: Streams,
    config: RobotConfig,
    node_xy: npt.ArrayLike,
    intent: bool | None = None,
    state: ReplayState | None = None,
    imu_upside_down: bool | None = None,
) -> list[MeasuredLeg]:
    """Per-leg readings of a recorded drive.

    Parameters
    ----------
    streams : Streams
        The drive's messages (checked first).
    config : RobotConfig
        The robot's settings (reach, timeout, guards, LiDAR geometry).
    node_xy : (n, 2) array
        Waypoint positions, local east/north metres (the model's graph).
    intent : bool, optional
        Use the plans (default: when there are any).
    state : ReplayState, optional
        Carry the robot's memory over from the previous piece of the same drive (updated).
    imu_upside_down : bool, optional
        The mounting the IMU readings were converted with (named in the mounting check's line).

    Returns
    -------
    list of MeasuredLeg
        In driving order; ``status`` a :class:`~.status.LegStatus`: reached, timed out, or abandoned before its timeout.

    Raises
    ------
    StreamError
        Malformed streams (lengths differ, stamps out of order).
    ImuMountingError
        The IMU's roll says it is mounted the other way up (:mod:`.mounting`).
    """
    streams.check()
    check_mounting(streams.imu.roll, imu_upside_down, "the recording's IMU")
    if intent is None:
        intent = len(streams.plan) > 0
    s = streams
    xy = np.ascontiguousarray(node_xy, dtype=np.float64).reshape(-1, 2)
    if intent and len(s.plan) and (s.plan.nodes.min(initial=0) < 0 or s.plan.nodes.max(initial=0) >= len(xy)):
        from spikenav.robot.streams import StreamError

        raise StreamError("a plan names a waypoint the map does not have")
    cap = (int(s.plan.nodes.shape[0]) + len(s.plan) + 1) if intent else (len(s.odom) + len(s.fix) + 1)
    out = np.zeros((cap, N_LCOL))
    ts = np.zeros((cap, 2), np.int64)
    ranges = s.scan.ranges if s.scan.ranges.ndim == 2 else s.scan.ranges.reshape(len(s.scan), -1)
    if ranges.shape[0] == 0:
        ranges = np.zeros((0, max(int(config.n_beams), 1)), np.float32)
    P = config.vector()
    state = state if state is not None else ReplayState()
    n = _run_kernel(s, P, xy, bool(intent), ranges, out, ts, state)
    return _legs_of(out, ts, n, config)


def handled_note(legs: list[MeasuredLeg]) -> str | None:
    """One line of the readings the legs held or rejected, and why (None: none were)."""
    from spikenav.robot.state import describe_handled

    total: dict[str, int] = {}
    for leg in legs:
        for k, n in leg.handled.items():
            total[k] = total.get(k, 0) + int(n)
    return describe_handled(total)
