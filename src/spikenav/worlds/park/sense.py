"""The world's half of a tick before the robot's command: pedestrians, terrain, IMU, LiDAR, GPS.

The sensors report what the real messages carry (the IMU an orientation quaternion, read back
through :mod:`spikenav.robot.units`), and the configured sensor faults are injected here, all
drawn from the one generator in a fixed order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spikenav.robot.units import fix_mm, quat_from_rpy, rpy_from_quat
from spikenav.worlds.park.faults import (
    C_GPS_DROPOUT,
    C_GPS_JUMP,
    C_IMU_SPIKE,
    C_LIDAR_MISSING,
    C_LIDAR_ZERO,
    F_GPS_DROPOUT,
    F_GPS_JUMP,
    F_GPS_JUMP_M,
    F_IMU_SPIKE,
    F_IMU_SPIKE_RAD,
    F_LIDAR_MISSING,
    F_LIDAR_ZERO,
)
from spikenav.worlds.park.indices import (
    DT,
    GEX,
    GEY,
    GPS_PERIOD,
    GPS_SIG,
    GPS_TAU,
    GPS_WHITE,
    IMU_HEAD,
    IMU_TILT,
    NOISE,
    PED_R,
    PSI,
    S_ROUGH,
    SCAN_MISSING,
    SCAN_ZERO,
    SPEED,
    TICK,
    TRACK,
    VPREV,
    WHEELBASE,
    X,
    Y,
)
from spikenav.worlds.park.lidar import cast_circle, cast_ground
from spikenav.worlds.park.pedestrians import move_pedestrians
from spikenav.worlds.park.terrain_kernels import height, surface_at

# The tick vector's slots sense_tick writes (leg.py imports the ones it reads: a list of names, not
# logic, not shared).
from spikenav.worlds.park.tick import (
    TV_C,
    TV_FIX,
    TV_FX,
    TV_FY,
    TV_PITCH_T,
    TV_PM,
    TV_PSIM,
    TV_QW,
    TV_QX,
    TV_QY,
    TV_QZ,
    TV_RM,
    TV_S,
    TV_SCAN,
    TV_SID,
    random_sign,
)


@njit(cache=True)
def sense_tick(W, P, H, tg, S, surf, circ, peds, road, road_cum, rng, hit, lohi, pxy, F, fc, rec, rrow, TV):
    """The world's half of a tick before the command: pedestrians, terrain, IMU, LiDAR, GPS.

    Writes the IMU's orientation quaternion (``TV_QX .. TV_QW``, what the driver reports) and
    the reading the robot takes from it (``TV_PM, TV_RM, TV_PSIM``), the scan state (``TV_SCAN``; when 0 the
    hits are in ``hit[lohi[0]..lohi[1]]`` and, with ``rec``, each beam's nearest return in
    ``rrow``) and the fix (``TV_FIX`` 1 with ``TV_FX, TV_FY``, possibly NaN) into ``TV``, and
    what :func:`act_tick` needs (heading, surface, grade) too. Advances the GPS tick in ``W``.

    One compiled function although long: it runs every 0.1 s tick of every leg, and its random
    draws must stay in this one order (same seed, same run), which splitting would obscure.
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
        spike = F[F_IMU_SPIKE_RAD] * random_sign(rng)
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
