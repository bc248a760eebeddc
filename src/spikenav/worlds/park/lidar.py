"""Compiled LiDAR: beams cast against circles (trees, pedestrians, obstacles) and the ground.

A beam is a *hit* when something returns within the obstacle range; the hits go to the robot's
obstacle logic (:mod:`spikenav.robot.obstacles`). When a leg is recorded, the nearest return
of each beam is kept in ``ranges`` (``rec`` true) for the LaserScan message.
"""

from __future__ import annotations

import math

from numba import njit

from spikenav.robot.sensing import wrap
from spikenav.worlds.park.indices import FOV_MIN, LIDAR_H, LIDAR_NOISE, LIDAR_STEP, N_BEAMS, OBS_RANGE
from spikenav.worlds.park.terrain_kernels import height

_GROUND_GATE_M = 0.12  # clearance under which the coarse ground check triggers a full scan
_GROUND_SAMPLES = 7


@njit(cache=True)
def cast_circle(x, y, psi, cx, cy, r, P, hit, rng, noise, lohi, rec, ranges):
    """Beams of a scan from (x, y, psi) that hit the circle (cx, cy, r) within range (noisy ranges)."""
    rmax = P[OBS_RANGE]
    dx = cx - x
    dy = cy - y
    d = math.sqrt(dx * dx + dy * dy)
    if d - r >= rmax:
        return
    if d <= r:
        d = r + 1e-3
    beta = wrap(math.atan2(dy, dx) - psi)
    alpha = math.asin(r / d)
    amin = P[FOV_MIN]
    da = P[LIDAR_STEP]
    nb = int(P[N_BEAMS])
    i0 = max(int(math.ceil((beta - alpha - amin) / da)), 0)
    i1 = min(int(math.floor((beta + alpha - amin) / da)), nb - 1)
    for i in range(i0, i1 + 1):
        dl = amin + i * da - beta
        sd = d * math.sin(dl)
        q = r * r - sd * sd
        if q < 0.0:
            continue
        rg = d * math.cos(dl) - math.sqrt(q) + P[LIDAR_NOISE] * noise * rng.normal()
        if rg < rmax:
            hit[i] = 1
            if rec and rg < ranges[i]:
                ranges[i] = rg
            if i < lohi[0]:
                lohi[0] = i
            if i > lohi[1]:
                lohi[1] = i


@njit(cache=True)
def cast_ground(x, y, psi, pitch, roll, H, tg, P, hit, lohi, rec, ranges):
    """Beams that hit rising ground: the beam plane is tilted with the body."""
    rmax = P[OBS_RANGE] * 0.97
    amin = P[FOV_MIN]
    da = P[LIDAR_STEP]
    nb = int(P[N_BEAMS])
    zs = height(H, tg, x, y) + P[LIDAR_H]
    sp = math.sin(pitch)
    sr = math.sin(roll)
    flagged = False
    for ring in range(2):
        rr = rmax if ring == 0 else 0.5 * rmax
        for k in range(12):
            a = amin + (k + 0.5) * (-2.0 * amin) / 12.0
            ca = math.cos(a)
            sa = math.sin(a)
            gx = x + rr * math.cos(psi + a)
            gy = y + rr * math.sin(psi + a)
            if zs + rr * (ca * sp + sa * sr) - height(H, tg, gx, gy) < _GROUND_GATE_M:
                flagged = True
                break
        if flagged:
            break
    if not flagged:
        return
    for i in range(0, nb, 2):  # 1 degree is fine for the wide ground returns
        a = amin + i * da
        ca = math.cos(a)
        sa = math.sin(a)
        cg = math.cos(psi + a)
        sg = math.sin(psi + a)
        slope = ca * sp + sa * sr
        for k in range(1, _GROUND_SAMPLES + 1):
            rr = rmax * k / _GROUND_SAMPLES
            if zs + rr * slope <= height(H, tg, x + rr * cg, y + rr * sg):
                hi = min(i + 1, nb - 1)
                hit[i] = 1
                hit[hi] = 1
                if rec:
                    if rr < ranges[i]:
                        ranges[i] = rr
                    if rr < ranges[hi]:
                        ranges[hi] = rr
                if i < lohi[0]:
                    lohi[0] = i
                if hi > lohi[1]:
                    lohi[1] = hi
                break
