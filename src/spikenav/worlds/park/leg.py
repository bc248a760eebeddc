"""One waypoint leg in the park: the world's physics and sensors around the shared robot.

Each 10 Hz tick the world moves the pedestrians, reads the terrain under the wheels and makes
the IMU reading, the LiDAR hits and (every ``gps_period_ticks``) a GPS fix, injecting the
configured sensor faults; the robot (:mod:`spikenav.robot`) guards each reading, updates its
estimate and measures, and its controller returns the command; the world then moves the robot
(collisions, surfaces), makes the driver currents and the wheel odometry, and the robot
consumes those and decides whether the leg is over. All randomness comes from the one
``np.random.Generator`` passed in, in a fixed order, so one seed makes runs bit-identical.

The sensors report what the real messages carry: the IMU an orientation quaternion (read back
through :mod:`spikenav.robot.units`), the drivers float32 currents, so a recorded drive replays
bit for bit. When ``tape`` has rows, every tick's raw sensor outputs, command, estimate and true pose are
written to it (and each beam's nearest return to ``ranges``) so the leg can be recorded as
messages (:mod:`spikenav.worlds.park.recorder`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spikenav.robot.controller import control, leg_status, start_leg
from spikenav.robot.legs import L_CUR, L_OBS, L_SLOPE, L_TICKS, N_LEG
from spikenav.robot.obstacles import on_scan, on_scan_lost
from spikenav.robot.sensing import on_current, on_fix, on_imu, on_odom
from spikenav.robot.state import DRIVE, EX, EY, MODE, N_HANDLED, N_RSTATE, PSIM, restart_memory
from spikenav.robot.status import KERNEL_GOING
from spikenav.worlds.park.act import act_tick
from spikenav.worlds.park.faults import (
    N_FAULT_COUNTERS,
    N_FAULT_PARAMS,
)
from spikenav.worlds.park.indices import (
    DT,
    GEX,
    GEY,
    GPS_SIG,
    N_BEAMS,
    N_WSTATE,
    NOISE,
    PSI,
    SPEED,
    TP_EX,
    TP_EY,
    TP_FIX,
    TP_FX,
    TP_FY,
    TP_IL,
    TP_IR,
    TP_ODO,
    TP_PSI,
    TP_PSIM,
    TP_QW,
    TP_QX,
    TP_QY,
    TP_QZ,
    TP_SCAN,
    TP_V,
    TP_W,
    TP_X,
    TP_Y,
    VPREV,
    T,
    X,
    Y,
)
from spikenav.worlds.park.pedestrians import init_pedestrians, move_pedestrians
from spikenav.worlds.park.sense import sense_tick

# The tick vector's slots run_leg passes on (sense.py imports the ones it writes: a list of names, not
# logic, not shared).
from spikenav.worlds.park.tick import (
    N_TV,
    TV_FIX,
    TV_FX,
    TV_FY,
    TV_IL,
    TV_IR,
    TV_ODO,
    TV_PM,
    TV_PSIM,
    TV_QW,
    TV_QX,
    TV_QY,
    TV_QZ,
    TV_RM,
    TV_SCAN,
)


@njit(cache=True)
def run_leg(
    W,
    P,
    R,
    RP,
    L,
    tx,
    ty,
    leg_closed,
    leg_len,
    H,
    tg,
    S,
    surf,
    circ,
    coll,
    peds,
    road,
    road_cum,
    closed_xy,
    rng,
    hit,
    pxy,
    F,
    fc,
    hc,
    tape,
    ranges,
):
    """Drive from the current pose toward waypoint (tx, ty) until the robot reaches it or times out.

    ``W`` (world state), ``R`` (robot state) and ``peds`` are updated in place; ``L`` receives
    the leg's accumulators (:mod:`spikenav.robot.legs`). ``F`` holds the fault rates and
    magnitudes; ``fc`` receives this leg's injected faults, ``hc`` the readings the robot
    handled. A fault kind with rate 0 draws no random numbers. Returns the robot's
    :func:`~spikenav.robot.controller.leg_status` (1 reached, -1 timed out).

    Its parameters are written out, not shared with :func:`truth_kernel`'s: numba takes no
    structs of arrays, so each compiled kernel lists the arrays it is given.

    Each tick is :func:`sense_tick` (the world), the robot's reading handlers and controller,
    :func:`act_tick` (the world) and the robot's current and odometry handlers.
    """
    dt = P[DT]
    rec = tape.shape[0] > 0
    fc[:] = 0
    hc[:] = 0
    start_leg(R, L)
    lohi = np.empty(2, np.int64)
    TV = np.zeros(N_TV)
    status = KERNEL_GOING
    k_tick = 0
    while status == KERNEL_GOING:
        rrow = ranges[k_tick] if rec else ranges[0]
        sense_tick(W, P, H, tg, S, surf, circ, peds, road, road_cum, rng, hit, lohi, pxy, F, fc, rec, rrow, TV)
        if rec:
            tape[k_tick, TP_QX] = TV[TV_QX]
            tape[k_tick, TP_QY] = TV[TV_QY]
            tape[k_tick, TP_QZ] = TV[TV_QZ]
            tape[k_tick, TP_QW] = TV[TV_QW]
        on_imu(R, RP, L, hc, dt, TV[TV_PM], TV[TV_RM], TV[TV_PSIM])
        if TV[TV_SCAN] == 0:
            on_scan(R, RP, hit, lohi[0], lohi[1])
        else:
            on_scan_lost(hc)
        if rec:
            tape[k_tick, TP_SCAN] = TV[TV_SCAN]
            tape[k_tick, TP_FIX] = TV[TV_FIX]
            if TV[TV_FIX] > 0.5:
                tape[k_tick, TP_FX] = TV[TV_FX]
                tape[k_tick, TP_FY] = TV[TV_FY]
        if TV[TV_FIX] > 0.5:
            on_fix(R, RP, hc, TV[TV_FX], TV[TV_FY])
        # -- the robot's controller
        v, w = control(R, RP, L, tx, ty)
        act_tick(W, P, v, w, surf, circ, coll, closed_xy, leg_closed, leg_len, tx, ty, rng, F, fc, TV)
        on_current(R, RP, L, hc, TV[TV_IL], TV[TV_IR])
        on_odom(R, TV[TV_ODO], dt)
        if rec:
            tape[k_tick, TP_V] = v
            tape[k_tick, TP_W] = w
            tape[k_tick, TP_IL] = TV[TV_IL]
            tape[k_tick, TP_IR] = TV[TV_IR]
            tape[k_tick, TP_ODO] = TV[TV_ODO]
            tape[k_tick, TP_EX] = R[EX]
            tape[k_tick, TP_EY] = R[EY]
            tape[k_tick, TP_PSIM] = R[PSIM]
            tape[k_tick, TP_X] = W[X]
            tape[k_tick, TP_Y] = W[Y]
            tape[k_tick, TP_PSI] = W[PSI]
        k_tick += 1
        status = leg_status(R, RP, L, tx, ty)
    W[T] += k_tick * dt
    return status


@njit(cache=True)
def truth_kernel(
    src_xy,
    dst_xy,
    closed,
    elen,
    reps,
    P,
    RP,
    H,
    tg,
    S,
    surf,
    circ,
    coll,
    road,
    road_cum,
    closed_xy,
    n_peds,
    ped_lo,
    ped_hi,
    ped_lat,
    rng,
    result,
):
    """Simulate every edge ``reps`` times from a fresh, aligned start; fill (E, reps, 4) raw measures.

    Columns: mean min-current [A], obstacle fraction, mean |pitch|+|roll| [rad], timed out (0/1).
    Its parameters and its call of :func:`run_leg` are written out, not shared (numba takes no
    structs of arrays).
    """
    W = np.zeros(N_WSTATE)
    R = np.zeros(N_RSTATE)
    L = np.zeros(N_LEG)
    hit = np.zeros(int(P[N_BEAMS]), np.int8)
    no_faults = np.zeros(N_FAULT_PARAMS)  # the truth is the world's model, not a faulty sensor's
    fc = np.zeros(N_FAULT_COUNTERS, np.int64)
    hc = np.zeros(N_HANDLED, np.int64)
    tape = np.zeros((0, 1))
    ranges = np.zeros((1, 1))
    peds = np.zeros((n_peds, 4))
    pxy = np.zeros((n_peds, 2))
    for e in range(src_xy.shape[0]):
        for k in range(reps):
            W[:] = 0.0
            R[:] = 0.0
            W[X] = src_xy[e, 0]
            W[Y] = src_xy[e, 1]
            W[PSI] = math.atan2(dst_xy[e, 1] - src_xy[e, 1], dst_xy[e, 0] - src_xy[e, 0])
            W[GEX] = P[GPS_SIG] * P[NOISE] * rng.normal()
            W[GEY] = P[GPS_SIG] * P[NOISE] * rng.normal()
            R[EX] = W[X] + W[GEX]
            R[EY] = W[Y] + W[GEY]
            W[VPREV] = P[SPEED]
            restart_memory(R, W[PSI])
            R[MODE] = DRIVE  # already aligned
            if n_peds:
                init_pedestrians(peds, road_cum, ped_lo, ped_hi, ped_lat, rng)
                for _ in range(20):  # settle positions (pxy) before the first scan
                    move_pedestrians(peds, road, road_cum, P[DT], pxy)
            # Written out, not shared: the compiled kernel takes its arrays one by one (no structs in numba).
            status = run_leg(
                W,
                P,
                R,
                RP,
                L,
                dst_xy[e, 0],
                dst_xy[e, 1],
                closed[e],
                elen[e],
                H,
                tg,
                S,
                surf,
                circ,
                coll,
                peds,
                road,
                road_cum,
                closed_xy,
                rng,
                hit,
                pxy,
                no_faults,
                fc,
                hc,
                tape,
                ranges,
            )
            n = max(L[L_TICKS], 1.0)
            result[e, k, 0] = L[L_CUR] / n
            result[e, k, 1] = L[L_OBS] / n
            result[e, k, 2] = L[L_SLOPE] / n
            result[e, k, 3] = 0.0 if status > 0 else 1.0
