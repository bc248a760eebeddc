"""Recorded drives through the shared robot: message streams in, per-leg readings out.

:func:`measure` merges the typed streams (:mod:`spikenav.robot.streams`) by stamp and calls the
same compiled handlers the simulated park calls tick by tick: the sensor guards and the position
estimate (:mod:`.sensing`), the obstacle verdict (:mod:`.obstacles`) and the leg accumulators.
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

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.robot.arrays import FloatArray, IntArray
from spikenav.robot.controller import count_tick, start_leg
from spikenav.robot.legs import L_REACHED, N_LEG, LegReading
from spikenav.robot.mounting import check_mounting
from spikenav.robot.obstacles import hits_from_ranges, on_scan, on_scan_lost
from spikenav.robot.params import P_DT, P_N_BEAMS, P_REACH, P_TIMEOUT_S, RobotConfig
from spikenav.robot.sensing import on_current, on_fix, on_imu, on_odom
from spikenav.robot.state import EX, EY, HPREV, N_HANDLED, WCMD, new_state, set_pose
from spikenav.robot.status import KERNEL_ABANDONED, KERNEL_REACHED, KERNEL_TIMED_OUT, LegStatus
from spikenav.robot.streams import NO_STAMP, PLACED_STAMP, Streams

# leg table columns (float) of the kernel's output
C_TRIAL, C_FROM, C_TO, C_STATUS = range(4)
N_LCOL = 4 + N_LEG + N_HANDLED


@njit(cache=True)
def _close(
    out: FloatArray,
    ts: IntArray,
    n: int,
    trial: int,
    frm: int,
    to: int,
    status: int,
    L: FloatArray,
    hc: IntArray,
    t0: int,
    t1: int,
) -> int:
    out[n, C_TRIAL] = trial
    out[n, C_FROM] = frm
    out[n, C_TO] = to
    out[n, C_STATUS] = status
    for k in range(N_LEG):
        out[n, 4 + k] = L[k]
    for k in range(N_HANDLED):
        out[n, 4 + N_LEG + k] = hc[k]
        hc[k] = 0
    ts[n, 0] = t0
    ts[n, 1] = t1
    return n + 1


@njit(cache=True)
def _nearest(xy: FloatArray, x: float, y: float, reach: float) -> int:
    best = -1
    bd = reach
    for i in range(xy.shape[0]):
        d = math.hypot(xy[i, 0] - x, xy[i, 1] - y)
        if d < bd:
            bd = d
            best = i
    return best


@njit(cache=True)
def _measure(
    P: FloatArray,
    xy: FloatArray,
    intent: bool,
    ti: IntArray,
    roll: FloatArray,
    pitch: FloatArray,
    yaw: FloatArray,
    tsc: IntArray,
    ranges: npt.NDArray[np.float32],
    tf: IntArray,
    fx: FloatArray,
    fy: FloatArray,
    tc: IntArray,
    cv: FloatArray,
    cw: FloatArray,
    tcur: IntArray,
    il: FloatArray,
    ir: FloatArray,
    to_: IntArray,
    ov: FloatArray,
    tp: IntArray,
    px: FloatArray,
    py: FloatArray,
    pyaw: FloatArray,
    tpl: IntArray,
    offs: IntArray,
    pnodes: IntArray,
    out: FloatArray,
    ts: IntArray,
    R: FloatArray,
    clk: IntArray,
) -> int:
    """Merge every stream by time and feed each message to the shared robot, leg by leg.

    One compiled loop on purpose: the merge keeps a cursor per stream and the robot's state in
    local arrays, so the messages of a long bag go through without a Python call each.
    """
    L = np.zeros(N_LEG)
    scratch = np.zeros(N_LEG)
    hc = np.zeros(N_HANDLED, np.int64)
    hit = np.zeros(max(int(P[P_N_BEAMS]), ranges.shape[1]), np.int8)
    ts_all = (ti, tsc, tf, tc, tcur, to_, tp, tpl)
    n_k = np.array(
        [ti.shape[0], tsc.shape[0], tf.shape[0], tc.shape[0], tcur.shape[0], to_.shape[0], tp.shape[0], tpl.shape[0]]
    )
    ptr = np.zeros(8, np.int64)
    timeout_ns = int(round(P[P_TIMEOUT_S] * 1e9))
    has_odom = to_.shape[0] > 0
    has_scan = tsc.shape[0] > 0
    tick_on_scan = tc.shape[0] == 0
    t_imu = clk[0]
    t_odom = clk[1]
    scan_seen = clk[2] > 0
    active = False
    trial = -1
    plan_k = -1
    pos = 0
    frm = -1
    tgt = -1
    t_leg = 0
    last_node = -1
    n = 0
    while True:
        kind = -1
        best = 0
        for k in range(8):
            if ptr[k] < n_k[k]:
                tk = ts_all[k][ptr[k]]
                if kind < 0 or tk < best:
                    kind = k
                    best = tk
        if kind < 0:
            break
        i = ptr[kind]
        ptr[kind] += 1
        t = best
        Lc = L if active else scratch
        check = False
        if kind == 0:  # imu
            dt = P[P_DT] if t_imu == PLACED_STAMP else ((t - t_imu) / 1e9 if t_imu != NO_STAMP else 0.0)
            t_imu = t
            if clk[3] == 0 or dt > 1.0:
                # not placed yet, or after a gap: the gyro cannot predict, take the heading as read
                R[HPREV] = yaw[i]
                R[WCMD] = 0.0
            on_imu(R, P, Lc, hc, dt, pitch[i], roll[i], yaw[i])
        elif kind == 1:  # scan
            scan_seen = True
            lo, hi, dead = hits_from_ranges(ranges[i], P, hit)
            if dead:
                for b in range(hit.shape[0]):
                    hit[b] = 0
                on_scan_lost(hc)
            else:
                on_scan(R, P, hit, lo, hi)
            if tick_on_scan:
                count_tick(R, Lc)
        elif kind == 2:  # fix
            if clk[3] == 0 and math.isfinite(fx[i]) and math.isfinite(fy[i]):
                set_pose(R, fx[i], fy[i], R[HPREV])  # no placement recorded: the first fix places the robot
                clk[3] = 1
            on_fix(R, P, hc, fx[i], fy[i])
            check = not has_odom
        elif kind == 3:  # cmd: one control tick
            R[WCMD] = cw[i]
            if has_scan and not scan_seen:
                on_scan_lost(hc)
            scan_seen = False
            count_tick(R, Lc)
        elif kind == 4:  # current
            on_current(R, P, Lc, hc, il[i], ir[i])
        elif kind == 5:  # odom
            dt = P[P_DT] if t_odom == PLACED_STAMP else ((t - t_odom) / 1e9 if t_odom != NO_STAMP else 0.0)
            t_odom = t
            on_odom(R, ov[i], dt)
            check = True
        elif kind == 6:  # pose: the robot was placed
            set_pose(R, px[i], py[i], pyaw[i])
            clk[3] = 1
            t_imu = PLACED_STAMP  # the first IMU and odometry after it count one tick
            t_odom = PLACED_STAMP
            if not intent:
                last_node = -1
                active = False
                trial += 1
        else:  # plan
            if active:
                st = KERNEL_TIMED_OUT if t - t_leg >= timeout_ns else KERNEL_ABANDONED
                n = _close(out, ts, n, trial, frm, tgt, st, L, hc, t_leg, t)
                active = False
            plan_k = i
            a, b = offs[i], offs[i + 1]
            trial += 1
            if b - a >= 2:
                pos = 0
                frm = pnodes[a]
                tgt = pnodes[a + 1]
                t_leg = t
                start_leg(R, L)
                active = True
        if not check:
            continue
        if intent:
            if not active:
                continue
            if math.hypot(xy[tgt, 0] - R[EX], xy[tgt, 1] - R[EY]) < P[P_REACH]:
                L[L_REACHED] = 1.0
                n = _close(out, ts, n, trial, frm, tgt, KERNEL_REACHED, L, hc, t_leg, t)
                pos += 1
                a, b = offs[plan_k], offs[plan_k + 1]
                if a + pos + 1 < b:
                    frm = tgt
                    tgt = pnodes[a + pos + 1]
                    t_leg = t
                    start_leg(R, L)
                else:
                    active = False
            elif t - t_leg >= timeout_ns:
                n = _close(out, ts, n, trial, frm, tgt, KERNEL_TIMED_OUT, L, hc, t_leg, t)
                active = False
        else:
            node = _nearest(xy, R[EX], R[EY], P[P_REACH])
            if node >= 0 and node != last_node:
                if last_node >= 0:
                    L[L_REACHED] = 1.0
                    n = _close(out, ts, n, trial, last_node, node, KERNEL_REACHED, L, hc, t_leg, t)
                elif trial < 0:
                    trial = 0
                last_node = node
                t_leg = t
                start_leg(R, L)
                active = True
    if active and intent:
        st = KERNEL_TIMED_OUT if best - t_leg >= timeout_ns else KERNEL_ABANDONED
        n = _close(out, ts, n, trial, frm, tgt, st, L, hc, t_leg, best)
    clk[0] = t_imu
    clk[1] = t_odom
    clk[2] = 1 if scan_seen else 0
    return n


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
    from spikenav.robot.state import HANDLED_KINDS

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
    n = _measure(
        P,
        xy,
        bool(intent),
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


def handled_note(legs: list[MeasuredLeg]) -> str | None:
    """One line of the readings the legs held or rejected, and why (None: none were)."""
    from spikenav.robot.state import describe_handled

    total: dict[str, int] = {}
    for leg in legs:
        for k, n in leg.handled.items():
            total[k] = total.get(k, 0) + int(n)
    return describe_handled(total)
