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
from spikenav.robot.sensing import on_current, on_fix, on_imu, on_odom, wrap
from spikenav.robot.state import DRIVE, EX, EY, MODE, N_HANDLED, N_RSTATE, PSIM, restart_memory
from spikenav.robot.status import KERNEL_GOING
from spikenav.robot.units import fix_mm, quat_from_rpy, rpy_from_quat
from spikenav.worlds.park.faults import (
    C_CURRENT_SPIKE,
    C_GPS_DROPOUT,
    C_GPS_JUMP,
    C_IMU_SPIKE,
    C_LIDAR_MISSING,
    C_LIDAR_ZERO,
    F_CURRENT_SPIKE,
    F_CURRENT_SPIKE_A,
    F_GPS_DROPOUT,
    F_GPS_JUMP,
    F_GPS_JUMP_M,
    F_IMU_SPIKE,
    F_IMU_SPIKE_RAD,
    F_LIDAR_MISSING,
    F_LIDAR_ZERO,
    N_FAULT_COUNTERS,
    N_FAULT_PARAMS,
)
from spikenav.worlds.park.indices import (
    CLOSE_R,
    DT,
    GEX,
    GEY,
    GPS_PERIOD,
    GPS_SIG,
    GPS_TAU,
    GPS_WHITE,
    I_IDLE,
    I_SPEED,
    IMU_HEAD,
    IMU_TILT,
    K_F,
    MG2,
    N_BEAMS,
    N_WSTATE,
    NOISE,
    PED_R,
    PSI,
    R_ROBOT,
    REGEN,
    S_CRR,
    S_INOISE,
    S_ROUGH,
    S_SPEEDF,
    SCAN_MISSING,
    SCAN_ZERO,
    SCRUB,
    SPEED,
    TICK,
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
    TRACK,
    VPREV,
    W_INPLACE,
    WHEELBASE,
    T,
    X,
    Y,
)
from spikenav.worlds.park.lidar import cast_circle, cast_ground
from spikenav.worlds.park.pedestrians import init_pedestrians, move_pedestrians
from spikenav.worlds.park.terrain_kernels import height, surface_at


@njit(cache=True)
def _sign(rng):
    return 1.0 if rng.random() < 0.5 else -1.0


# ---- per-tick values the world's two halves share (vector ``TV`` of sense_tick / act_tick)
(TV_C, TV_S, TV_SID, TV_PITCH_T, TV_PM, TV_RM, TV_PSIM, TV_SCAN, TV_FIX, TV_FX, TV_FY, TV_IL, TV_IR,
 TV_ODO, TV_QX, TV_QY, TV_QZ, TV_QW) = range(18)
N_TV = 18


@njit(cache=True)
def sense_tick(W, P, H, tg, S, surf, circ, peds, road, road_cum, rng, hit, lohi, pxy, F, fc, rec, rrow, TV):
    """The world's half of a tick before the command: pedestrians, terrain, IMU, LiDAR, GPS.

    Writes the IMU's orientation quaternion (``TV_QX .. TV_QW``, what the driver reports) and
    the reading the robot takes from it (``TV_PM, TV_RM, TV_PSIM``), the scan state (``TV_SCAN``; when 0 the
    hits are in ``hit[lohi[0]..lohi[1]]`` and, with ``rec``, each beam's nearest return in
    ``rrow``) and the fix (``TV_FIX`` 1 with ``TV_FX, TV_FY``, possibly NaN) into ``TV``, and
    what :func:`act_tick` needs (heading, surface, grade) too. Advances the GPS tick in ``W``.
    """
    dt = P[DT]
    noise = P[NOISE]
    speed = P[SPEED]
    a2 = 0.5 * P[WHEELBASE]
    b2 = 0.5 * P[TRACK]
    gps_period = int(P[GPS_PERIOD])
    nped = peds.shape[0]
    x, y, psi = W[X], W[Y], W[PSI]
    if nped:
        move_pedestrians(peds, road, road_cum, dt, pxy)
    # -- terrain under the wheels, surface vibration, the IMU reading
    c = math.cos(psi)
    s = math.sin(psi)
    hf = height(H, tg, x + c * a2, y + s * a2)
    hb = height(H, tg, x - c * a2, y - s * a2)
    hl = height(H, tg, x - s * b2, y + c * b2)
    hr = height(H, tg, x + s * b2, y - c * b2)
    pitch_t = math.atan2(hf - hb, 2.0 * a2)
    roll_t = math.atan2(hl - hr, 2.0 * b2)
    sid = surface_at(S, tg, x, y)
    rough = surf[sid, S_ROUGH]
    vib = rough * (0.3 + 0.7 * min(W[VPREV] / speed, 1.0)) * noise
    pitch = pitch_t + vib * rng.normal()
    roll = roll_t + vib * rng.normal()
    pm = pitch + P[IMU_TILT] * noise * rng.normal()
    rm = roll + P[IMU_TILT] * noise * rng.normal()
    psim = psi + P[IMU_HEAD] * noise * rng.normal()
    if F[F_IMU_SPIKE] > 0.0 and rng.random() < F[F_IMU_SPIKE]:
        fc[C_IMU_SPIKE] += 1
        axis = rng.random()
        spike = F[F_IMU_SPIKE_RAD] * _sign(rng)
        if axis < 1.0 / 3.0:
            pm += spike
        elif axis < 2.0 / 3.0:
            rm += spike
        else:
            psim += spike
    TV[TV_C], TV[TV_S], TV[TV_SID], TV[TV_PITCH_T] = c, s, sid, pitch_t
    # the IMU driver reports an orientation quaternion; the robot reads it back (robot.units)
    qx, qy, qz, qw = quat_from_rpy(rm, -pm, psim)
    TV[TV_QX], TV[TV_QY], TV[TV_QZ], TV[TV_QW] = qx, qy, qz, qw
    rm, pm, psim = rpy_from_quat(qx, qy, qz, qw)
    TV[TV_PM], TV[TV_RM], TV[TV_PSIM] = pm, rm, psim
    # -- LiDAR
    scan_state = 0
    if F[F_LIDAR_MISSING] + F[F_LIDAR_ZERO] > 0.0:
        u = rng.random()
        if u < F[F_LIDAR_MISSING]:
            scan_state = SCAN_MISSING
            fc[C_LIDAR_MISSING] += 1
        elif u < F[F_LIDAR_MISSING] + F[F_LIDAR_ZERO]:
            scan_state = SCAN_ZERO  # every range 0: the driver's "no return", so no beam is usable
            fc[C_LIDAR_ZERO] += 1
    if scan_state == 0:
        if rec:
            rrow[:] = np.inf
        lohi[0] = hit.shape[0]
        lohi[1] = -1
        for k in range(circ.shape[0]):
            cast_circle(x, y, psi, circ[k, 0], circ[k, 1], circ[k, 2], P, hit, rng, noise, lohi, rec, rrow)
        for k in range(nped):
            cast_circle(x, y, psi, pxy[k, 0], pxy[k, 1], P[PED_R], P, hit, rng, noise, lohi, rec, rrow)
        cast_ground(x, y, psi, pitch, roll, H, tg, P, hit, lohi, rec, rrow)
    TV[TV_SCAN] = scan_state
    # -- GPS fix
    TV[TV_FIX] = 0.0
    tick = int(W[TICK]) + 1
    if tick >= gps_period:
        tick = 0
        ph = math.exp(-dt * gps_period / P[GPS_TAU])
        q_gps = P[GPS_SIG] * math.sqrt(1.0 - ph * ph)
        W[GEX] = W[GEX] * ph + q_gps * noise * rng.normal()
        W[GEY] = W[GEY] * ph + q_gps * noise * rng.normal()
        fx = x + W[GEX] + P[GPS_WHITE] * noise * rng.normal()
        fy = y + W[GEY] + P[GPS_WHITE] * noise * rng.normal()
        if F[F_GPS_DROPOUT] > 0.0 and rng.random() < F[F_GPS_DROPOUT]:
            fx = math.nan
            fy = math.nan
            fc[C_GPS_DROPOUT] += 1
        elif F[F_GPS_JUMP] > 0.0 and rng.random() < F[F_GPS_JUMP]:
            a = 2.0 * math.pi * rng.random()
            fx += F[F_GPS_JUMP_M] * math.cos(a)
            fy += F[F_GPS_JUMP_M] * math.sin(a)
            fc[C_GPS_JUMP] += 1
        TV[TV_FIX], TV[TV_FX], TV[TV_FY] = 1.0, fix_mm(fx), fix_mm(fy)  # the receiver reports millimetres
    W[TICK] = tick


@njit(cache=True)
def act_tick(W, P, v, w, surf, circ, coll, closed_xy, leg_closed, leg_len, tx, ty, rng, F, fc, TV):
    """The world's half of a tick after the command (v, w): motion, collisions, currents, odometry.

    Moves the true pose in ``W``; writes the driver currents (``TV_IL, TV_IR``) and the wheel
    speed (``TV_ODO``) into ``TV``. ``leg_closed`` (a barrier halfway to (tx, ty), ``leg_len``
    from the leg's start) stops the robot before the target.
    """
    dt = P[DT]
    noise = P[NOISE]
    b2 = 0.5 * P[TRACK]
    mg2 = P[MG2]
    rr_robot = P[R_ROBOT]
    x, y, psi = W[X], W[Y], W[PSI]
    c, s = TV[TV_C], TV[TV_S]
    sid = int(TV[TV_SID])
    pitch_t = TV[TV_PITCH_T]
    crr = surf[sid, S_CRR]
    rough = surf[sid, S_ROUGH]
    sf = surf[sid, S_SPEEDF]
    va = v * sf * (1.0 + 0.02 * noise * rng.normal()) if v > 0.0 else 0.0
    wa = w * (1.0 + 0.03 * noise * rng.normal())
    if v > 0.0:
        wa += 0.5 * rough * noise * rng.normal()
    nx = x + va * dt * c
    ny = y + va * dt * s
    stall = False
    if va > 0.0:
        for k in range(coll.shape[0] + circ.shape[0]):
            if k < coll.shape[0]:
                cx, cy, cr = coll[k, 0], coll[k, 1], coll[k, 2]
            else:
                kk = k - coll.shape[0]
                cx, cy, cr = circ[kk, 0], circ[kk, 1], circ[kk, 2]
            dn = math.hypot(nx - cx, ny - cy)
            if dn < cr + rr_robot and dn < math.hypot(x - cx, y - cy):
                stall = True
                break
        if not stall:
            for k in range(closed_xy.shape[0]):
                dn = math.hypot(nx - closed_xy[k, 0], ny - closed_xy[k, 1])
                if dn < P[CLOSE_R] and dn < math.hypot(x - closed_xy[k, 0], y - closed_xy[k, 1]):
                    stall = True
                    break
        if not stall and leg_closed:
            dn = math.hypot(nx - tx, ny - ty)
            if dn < 0.5 * leg_len and dn < math.hypot(x - tx, y - ty):
                stall = True
    if stall:
        va = 0.0
    else:
        W[X] = nx
        W[Y] = ny
    W[PSI] = wrap(psi + wa * dt)
    # -- driver currents (skid steer): grade + rolling + scrub, regeneration when braking
    if stall:
        f_long = 0.6 * mg2  # pushing against a bench: wheels at the traction limit
    elif v > 0.0:
        f_long = mg2 * (crr * math.cos(pitch_t) + math.sin(pitch_t))
    else:
        f_long = mg2 * math.sin(pitch_t)  # holding on the slope while turning in place
    f_s = P[SCRUB] * mg2 * min(abs(wa) / P[W_INPLACE], 1.0)
    sgn = 1.0 if wa > 0.0 else -1.0
    i_l = 0.0
    i_r = 0.0
    for side_k in range(2):
        ks = -1.0 if side_k == 0 else 1.0  # left, right
        vs = (v if stall else va) + ks * wa * b2
        fs = f_long + ks * sgn * f_s
        motoring = fs * vs >= 0.0
        i_side = P[I_IDLE] + P[I_SPEED] * abs(vs) + (abs(fs) if motoring else P[REGEN] * abs(fs)) / P[K_F]
        i_side += surf[sid, S_INOISE] * noise * rng.normal()
        if i_side < 0.0:
            i_side = 0.0
        if side_k == 0:
            i_l = i_side
        else:
            i_r = i_side
    if F[F_CURRENT_SPIKE] > 0.0 and rng.random() < F[F_CURRENT_SPIKE]:
        spike = F[F_CURRENT_SPIKE_A] * _sign(rng)
        i_l += spike  # a spike on the bridge's reading: both drivers' values move
        i_r += spike
        fc[C_CURRENT_SPIKE] += 1
    # -- wheel odometry (the wheels stall against a bench, spin in roots)
    TV[TV_IL] = float(np.float32(i_l))  # jackal_msgs/DriveFeedback.current is a float32
    TV[TV_IR] = float(np.float32(i_r))
    TV[TV_ODO] = 0.0 if stall else v
    W[VPREV] = va


@njit(cache=True)
def run_leg(W, P, R, RP, L, tx, ty, leg_closed, leg_len, H, tg, S, surf, circ, coll, peds, road, road_cum,
            closed_xy, rng, hit, pxy, F, fc, hc, tape, ranges):
    """Drive from the current pose toward waypoint (tx, ty) until the robot reaches it or times out.

    ``W`` (world state), ``R`` (robot state) and ``peds`` are updated in place; ``L`` receives
    the leg's accumulators (:mod:`spikenav.robot.legs`). ``F`` holds the fault rates and
    magnitudes; ``fc`` receives this leg's injected faults, ``hc`` the readings the robot
    handled. A fault kind with rate 0 draws no random numbers. Returns the robot's
    :func:`~spikenav.robot.controller.leg_status` (1 reached, -1 timed out).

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
def truth_kernel(src_xy, dst_xy, closed, elen, reps, P, RP, H, tg, S, surf, circ, coll, road, road_cum, closed_xy,
                 n_peds, ped_lo, ped_hi, ped_lat, rng, result):
    """Simulate every edge ``reps`` times from a fresh, aligned start; fill (E, reps, 4) raw measures.

    Columns: mean min-current [A], obstacle fraction, mean |pitch|+|roll| [rad], timed out (0/1).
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
            status = run_leg(W, P, R, RP, L, dst_xy[e, 0], dst_xy[e, 1], closed[e], elen[e], H, tg, S, surf, circ,
                             coll, peds, road, road_cum, closed_xy, rng, hit, pxy, no_faults, fc, hc, tape, ranges)
            n = max(L[L_TICKS], 1.0)
            result[e, k, 0] = L[L_CUR] / n
            result[e, k, 1] = L[L_OBS] / n
            result[e, k, 2] = L[L_SLOPE] / n
            result[e, k, 3] = 0.0 if status > 0 else 1.0
