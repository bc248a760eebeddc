"""The compiled loop of :func:`spikenav.robot.replay.measure`: every stream merged by stamp, fed to the shared robot.

Its output is a table of legs, one row each: the trial, the leg's waypoints, how it ended
(:mod:`.status`), its accumulators and its handled-readings counts (columns ``C_*``).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.robot.arrays import FloatArray, IntArray
from spikenav.robot.controller import count_tick, start_leg
from spikenav.robot.legs import L_REACHED, N_LEG
from spikenav.robot.obstacles import hits_from_ranges, on_scan, on_scan_lost
from spikenav.robot.params import P_DT, P_N_BEAMS, P_REACH, P_TIMEOUT_S
from spikenav.robot.sensing import on_current, on_fix, on_imu, on_odom
from spikenav.robot.state import EX, EY, HPREV, N_HANDLED, WCMD, set_pose
from spikenav.robot.status import KERNEL_ABANDONED, KERNEL_REACHED, KERNEL_TIMED_OUT
from spikenav.robot.streams import NO_STAMP, PLACED_STAMP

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
def measure_kernel(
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
