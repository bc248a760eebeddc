"""Numba kernels of the simulator: one call drives a whole waypoint leg at 10 Hz.

Everything per tick (pedestrians, terrain contact, IMU, LiDAR ray casting against circles and
the ground, GPS and its filter, the controller, motor currents, motion with collisions and the
cost measures) runs here, over plain arrays, so a trial costs well under a millisecond per
simulated second. All randomness comes from the ``np.random.Generator`` passed in, so one
seeded generator makes runs bit-identical.

Frames: ``x`` east, ``y`` north (metres), heading ``psi`` counter-clockwise from east. LiDAR
beam angles are counter-clockwise from the robot's forward axis (left positive); pitch is
positive nose-up, roll positive left-side-up.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .faults import (
    C_CURRENT_HELD, C_CURRENT_SPIKE, C_GPS_DROPOUT, C_GPS_HELD, C_GPS_JUMP, C_GPS_REJECTED, C_IMU_HELD,
    C_IMU_SPIKE, C_LIDAR_HELD, C_LIDAR_MISSING, C_LIDAR_ZERO, F_CURRENT_SPIKE, F_CURRENT_SPIKE_A, F_GPS_DROPOUT,
    F_GPS_JUMP, F_GPS_JUMP_M, F_IMU_SPIKE, F_IMU_SPIKE_RAD, F_LIDAR_MISSING, F_LIDAR_ZERO, N_COUNTERS,
    N_FAULT_PARAMS,
)

# ---- parameter vector indices (built by World._params)
DT, SPEED, W_DRIVE, W_INPLACE, KP, R_ROBOT, TRACK, WHEELBASE, MG2, I_IDLE = range(10)
I_SPEED, K_F, REGEN, SCRUB, GPS_SIG, GPS_TAU, GPS_WHITE, GPS_PERIOD, GPS_ALPHA, IMU_HEAD = range(10, 20)
IMU_TILT, LIDAR_H, FOV_MIN, LIDAR_STEP, N_BEAMS, LIDAR_NOISE, HEAD_TOL, REACH, TIMEOUT_TICKS, OBS_RANGE = range(20, 30)
MIN_RUN, WIN_LO, WIN_HI, AVOID_TICKS, PED_R, NOISE, CLOSE_R, GPS_GATE, TILT_LIMIT, HEAD_GATE = range(30, 40)
CUR_LIMIT = 40
N_PARAMS = 41

# ---- robot state vector indices. The second row is the robot's memory for bad readings:
# the last accepted GPS fix and its age, the last heading reading and turn command (the gyro
# prediction), the last good tilt and current readings, the last good scan's verdict.
X, Y, PSI, EX, EY, GEX, GEY, T, TICK, AVOID, ADIR, MODE, WASBLK, VPREV = range(14)
LGX, LGY, LGAGE, HPREV, WCMD, LPITCH, LROLL, LCUR, HIN, HBLK, HSIDE = range(14, 25)
N_STATE = 25
N_STATE_V1 = 14  # world state version 1 had only the first row
ROTATE, DRIVE = 0.0, 1.0

# ---- per-leg output vector indices
O_TICKS, O_CUR, O_OBS, O_SLOPE, O_SLOPE_N, O_REACHED = range(6)
N_OUT = 6

# ---- surface table columns
S_CRR, S_ROUGH, S_INOISE, S_SPEEDF = range(4)

_GROUND_GATE_M = 0.12  # clearance under which the coarse ground check triggers a full scan
_GROUND_SAMPLES = 7


@njit(cache=True)
def wrap(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def height(H, tg, x, y):
    """Bilinear height of the terrain grid ``H`` (``tg`` = x0, y0, 1/res) at (x, y), clamped at the border."""
    fx = (x - tg[0]) * tg[2]
    fy = (y - tg[1]) * tg[2]
    ny, nx = H.shape
    i = int(math.floor(fx))
    j = int(math.floor(fy))
    if i < 0:
        i, fx = 0, 0.0
    elif i > nx - 2:
        i, fx = nx - 2, float(nx - 1)
    if j < 0:
        j, fy = 0, 0.0
    elif j > ny - 2:
        j, fy = ny - 2, float(ny - 1)
    tx = fx - i
    ty = fy - j
    return (H[j, i] * (1.0 - tx) + H[j, i + 1] * tx) * (1.0 - ty) + (H[j + 1, i] * (1.0 - tx) + H[j + 1, i + 1] * tx) * ty


@njit(cache=True)
def surface_at(S, tg, x, y):
    """Surface id of the nearest cell of the surface grid ``S``."""
    ny, nx = S.shape
    i = min(max(int(math.floor((x - tg[0]) * tg[2] + 0.5)), 0), nx - 1)
    j = min(max(int(math.floor((y - tg[1]) * tg[2] + 0.5)), 0), ny - 1)
    return S[j, i]


@njit(cache=True)
def heights_at(H, tg, xy):
    """Vectorised :func:`height` over an (n, 2) array."""
    out = np.empty(xy.shape[0])
    for k in range(xy.shape[0]):
        out[k] = height(H, tg, xy[k, 0], xy[k, 1])
    return out


@njit(cache=True)
def init_pedestrians(peds, road_cum, speed_lo, speed_hi, lateral, rng):
    """Random pedestrians on the road: arc position, lateral offset, speed, direction."""
    L = road_cum[road_cum.shape[0] - 1]
    for p in range(peds.shape[0]):
        peds[p, 0] = rng.random() * L
        peds[p, 1] = (2.0 * rng.random() - 1.0) * lateral
        peds[p, 2] = speed_lo + (speed_hi - speed_lo) * rng.random()
        peds[p, 3] = 1.0 if rng.random() < 0.5 else -1.0


@njit(cache=True)
def _move_pedestrians(peds, road, road_cum, dt, pxy):
    L = road_cum[road_cum.shape[0] - 1]
    nseg = road.shape[0] - 1
    for p in range(peds.shape[0]):
        s = peds[p, 0] + peds[p, 3] * peds[p, 2] * dt
        if s < 0.0:
            s = -s
            peds[p, 3] = 1.0
        elif s > L:
            s = 2.0 * L - s
            peds[p, 3] = -1.0
        peds[p, 0] = s
        j = 0
        while j < nseg - 1 and road_cum[j + 1] < s:
            j += 1
        seg = road_cum[j + 1] - road_cum[j]
        ux = (road[j + 1, 0] - road[j, 0]) / seg
        uy = (road[j + 1, 1] - road[j, 1]) / seg
        t = s - road_cum[j]
        pxy[p, 0] = road[j, 0] + t * ux - peds[p, 1] * uy
        pxy[p, 1] = road[j, 1] + t * uy + peds[p, 1] * ux


@njit(cache=True)
def _cast_circle(x, y, psi, cx, cy, r, P, hit, rng, noise, lohi):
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
            if i < lohi[0]:
                lohi[0] = i
            if i > lohi[1]:
                lohi[1] = i


@njit(cache=True)
def _cast_ground(x, y, psi, pitch, roll, H, tg, P, hit, lohi):
    # The beam plane is tilted with the body; the ground "returns" where it rises through it.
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
                if i < lohi[0]:
                    lohi[0] = i
                if hi > lohi[1]:
                    lohi[1] = hi
                break


@njit(cache=True)
def _runs(hit, lo, hi, P):
    """(in_view, blocked, side) from the beam hits; resets ``hit`` on the way."""
    min_run = int(P[MIN_RUN])
    wlo = int(P[WIN_LO])
    whi = int(P[WIN_HI])
    centre = 0.5 * (wlo + whi)
    run = 0
    wrun = 0
    in_view = False
    blocked = False
    side = 0.0
    for i in range(lo, hi + 1):
        if hit[i]:
            run += 1
            if run >= min_run:
                in_view = True
            if wlo <= i <= whi:
                wrun += 1
                side += i - centre
                if wrun >= min_run:
                    blocked = True
            else:
                wrun = 0
            hit[i] = 0
        else:
            run = 0
            wrun = 0
    return in_view, blocked, side


@njit(cache=True)
def _sign(rng):
    return 1.0 if rng.random() < 0.5 else -1.0


@njit(cache=True)
def init_memory(st):
    """Start the robot's reading memory from its current state (after a reset or a carry)."""
    st[LGX] = st[EX]
    st[LGY] = st[EY]
    st[LGAGE] = 0.0
    st[HPREV] = st[PSI]
    st[WCMD] = 0.0


@njit(cache=True)
def run_leg(st, P, tx, ty, leg_closed, leg_len, H, tg, S, surf, circ, coll, peds, road, road_cum, closed_xy,
            rng, out, hit, pxy, F, fc):
    """Drive from the current pose toward waypoint (tx, ty) until reached or timed out.

    ``st`` (robot state) and ``peds`` are updated in place; ``out`` receives the raw measures.
    ``F`` holds the fault rates and magnitudes (:class:`~spikenav.world.faults.SensorFaults`);
    ``fc`` receives this leg's fault and handling counters (indices ``C_*`` of
    :mod:`spikenav.world.faults`). A fault kind with rate 0 draws no random numbers.
    """
    dt = P[DT]
    noise = P[NOISE]
    speed = P[SPEED]
    a2 = 0.5 * P[WHEELBASE]
    b2 = 0.5 * P[TRACK]
    mg2 = P[MG2]
    rr_robot = P[R_ROBOT]
    max_ticks = int(P[TIMEOUT_TICKS])
    gps_period = int(P[GPS_PERIOD])
    ph = math.exp(-dt * gps_period / P[GPS_TAU])
    q_gps = P[GPS_SIG] * math.sqrt(1.0 - ph * ph)
    nped = peds.shape[0]
    x, y, psi = st[X], st[Y], st[PSI]
    ex, ey, gex, gey = st[EX], st[EY], st[GEX], st[GEY]
    tick = int(st[TICK])
    avoid = int(st[AVOID])
    adir = st[ADIR]
    mode = st[MODE]
    wasblk = st[WASBLK] > 0.5
    vprev = st[VPREV]
    lgx, lgy, lgage = st[LGX], st[LGY], st[LGAGE]
    hprev, wcmd = st[HPREV], st[WCMD]
    lpitch, lroll, lcur = st[LPITCH], st[LROLL], st[LCUR]
    hin, hblk, hside = st[HIN] > 0.5, st[HBLK] > 0.5, st[HSIDE]
    gps_gate, speed_gate = P[GPS_GATE], 1.5 * speed
    lidar_faults = F[F_LIDAR_MISSING] + F[F_LIDAR_ZERO] > 0.0
    fc[:] = 0
    lohi = np.empty(2, np.int64)
    ticks = 0
    cur_sum = 0.0
    obs = 0
    ssum = 0.0
    reached = 0
    for _ in range(max_ticks):
        if nped:
            _move_pedestrians(peds, road, road_cum, dt, pxy)
        # -- terrain under the wheels, surface vibration
        c = math.cos(psi)
        s = math.sin(psi)
        hf = height(H, tg, x + c * a2, y + s * a2)
        hb = height(H, tg, x - c * a2, y - s * a2)
        hl = height(H, tg, x - s * b2, y + c * b2)
        hr = height(H, tg, x + s * b2, y - c * b2)
        pitch_t = math.atan2(hf - hb, 2.0 * a2)
        roll_t = math.atan2(hl - hr, 2.0 * b2)
        sid = surface_at(S, tg, x, y)
        crr = surf[sid, S_CRR]
        rough = surf[sid, S_ROUGH]
        vib = rough * (0.3 + 0.7 * min(vprev / speed, 1.0)) * noise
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
        # IMU outliers: a tilt no terrain here can give, or a heading the gyro cannot explain,
        # is replaced by the last good tilt / the predicted heading.
        if not (abs(pm) <= P[TILT_LIMIT]):
            pm = lpitch
            fc[C_IMU_HELD] += 1
        lpitch = pm
        if not (abs(rm) <= P[TILT_LIMIT]):
            rm = lroll
            fc[C_IMU_HELD] += 1
        lroll = rm
        predicted = hprev + wcmd * dt
        if not (abs(wrap(psim - predicted)) <= P[HEAD_GATE]):
            psim = predicted
            fc[C_IMU_HELD] += 1
        hprev = psim
        # -- LiDAR
        scan_ok = True
        if lidar_faults:
            u = rng.random()
            if u < F[F_LIDAR_MISSING]:
                scan_ok = False
                fc[C_LIDAR_MISSING] += 1
            elif u < F[F_LIDAR_MISSING] + F[F_LIDAR_ZERO]:
                scan_ok = False  # every range 0: the driver's "no return", so no beam is usable
                fc[C_LIDAR_ZERO] += 1
        in_view = False
        blocked = False
        side = 0.0
        if scan_ok:
            lohi[0] = hit.shape[0]
            lohi[1] = -1
            for k in range(circ.shape[0]):
                _cast_circle(x, y, psi, circ[k, 0], circ[k, 1], circ[k, 2], P, hit, rng, noise, lohi)
            for k in range(nped):
                _cast_circle(x, y, psi, pxy[k, 0], pxy[k, 1], P[PED_R], P, hit, rng, noise, lohi)
            _cast_ground(x, y, psi, pitch, roll, H, tg, P, hit, lohi)
            if lohi[1] >= lohi[0]:
                in_view, blocked, side = _runs(hit, lohi[0], lohi[1], P)
            hin, hblk, hside = in_view, blocked, side
        else:
            # No reading says nothing about the way ahead: keep the last scan's verdict.
            in_view, blocked, side = hin, hblk, hside
            fc[C_LIDAR_HELD] += 1
        # -- GPS fix and light complementary filter
        tick += 1
        lgage += dt
        if tick >= gps_period:
            tick = 0
            gex = gex * ph + q_gps * noise * rng.normal()
            gey = gey * ph + q_gps * noise * rng.normal()
            fx = x + gex + P[GPS_WHITE] * noise * rng.normal()
            fy = y + gey + P[GPS_WHITE] * noise * rng.normal()
            if F[F_GPS_DROPOUT] > 0.0 and rng.random() < F[F_GPS_DROPOUT]:
                fx = math.nan
                fy = math.nan
                fc[C_GPS_DROPOUT] += 1
            elif F[F_GPS_JUMP] > 0.0 and rng.random() < F[F_GPS_JUMP]:
                a = 2.0 * math.pi * rng.random()
                fx += F[F_GPS_JUMP_M] * math.cos(a)
                fy += F[F_GPS_JUMP_M] * math.sin(a)
                fc[C_GPS_JUMP] += 1
            if not (math.isfinite(fx) and math.isfinite(fy)):
                fc[C_GPS_HELD] += 1  # no fix: dead reckoning carries the estimate
            elif math.hypot(fx - lgx, fy - lgy) > gps_gate + speed_gate * lgage:
                fc[C_GPS_REJECTED] += 1  # farther than the robot could have driven since the last good fix
            else:
                lgx, lgy, lgage = fx, fy, 0.0
                ex += P[GPS_ALPHA] * (fx - ex)
                ey += P[GPS_ALPHA] * (fy - ey)
        # -- controller
        err = wrap(math.atan2(ty - ey, tx - ex) - psim)
        v = 0.0
        w = 0.0
        if blocked:
            if not wasblk:
                adir = -1.0 if side > 0.0 else 1.0  # turn away from the obstacle's side
            wasblk = True
            w = adir * P[W_INPLACE]
        else:
            if wasblk:
                avoid = int(P[AVOID_TICKS])  # clear: commit to a short straight drive past it
                wasblk = False
            if avoid > 0:
                avoid -= 1
                v = speed
            else:
                if mode == ROTATE and abs(err) < P[HEAD_TOL]:
                    mode = DRIVE
                elif mode == DRIVE and abs(err) > P[HEAD_TOL]:
                    mode = ROTATE
                if mode == ROTATE:
                    w = P[W_INPLACE] if err > 0.0 else -P[W_INPLACE]
                else:
                    v = speed
                    w = min(max(P[KP] * err, -P[W_DRIVE]), P[W_DRIVE])
        wcmd = w
        # -- motion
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
            x = nx
            y = ny
        psi = wrap(psi + wa * dt)
        # -- motor currents (skid steer): grade + rolling + scrub, regeneration when braking
        if stall:
            f_long = 0.6 * mg2  # pushing against a bench: wheels at the traction limit
        elif v > 0.0:
            f_long = mg2 * (crr * math.cos(pitch_t) + math.sin(pitch_t))
        else:
            f_long = mg2 * math.sin(pitch_t)  # holding on the slope while turning in place
        f_s = P[SCRUB] * mg2 * min(abs(wa) / P[W_INPLACE], 1.0)
        sgn = 1.0 if wa > 0.0 else -1.0
        i_min = 1e9
        for side_k in range(2):
            ks = -1.0 if side_k == 0 else 1.0  # left, right
            vs = (v if stall else va) + ks * wa * b2
            fs = f_long + ks * sgn * f_s
            motoring = fs * vs >= 0.0
            i_side = P[I_IDLE] + P[I_SPEED] * abs(vs) + (abs(fs) if motoring else P[REGEN] * abs(fs)) / P[K_F]
            i_side += surf[sid, S_INOISE] * noise * rng.normal()
            if i_side < 0.0:
                i_side = 0.0
            if i_side < i_min:
                i_min = i_side
        if F[F_CURRENT_SPIKE] > 0.0 and rng.random() < F[F_CURRENT_SPIKE]:
            i_min += F[F_CURRENT_SPIKE_A] * _sign(rng)
            fc[C_CURRENT_SPIKE] += 1
        # A current the motors cannot draw is a bad reading: keep the last good one.
        if not (0.0 <= i_min <= P[CUR_LIMIT]):
            i_min = lcur
            fc[C_CURRENT_HELD] += 1
        lcur = i_min
        # -- odometry dead reckoning (wheels stall against a bench, spin in roots)
        odo = 0.0 if stall else v * dt
        ex += odo * math.cos(psim)
        ey += odo * math.sin(psim)
        vprev = va
        # -- measures for the waypoint being entered
        ticks += 1
        cur_sum += i_min
        if in_view:
            obs += 1
        ssum += abs(pm) + abs(rm)
        if math.hypot(tx - ex, ty - ey) < P[REACH]:
            reached = 1
            break
    st[X], st[Y], st[PSI] = x, y, psi
    st[EX], st[EY], st[GEX], st[GEY] = ex, ey, gex, gey
    st[T] += ticks * dt
    st[TICK] = tick
    st[AVOID] = avoid
    st[ADIR] = adir
    st[MODE] = mode
    st[WASBLK] = 1.0 if wasblk else 0.0
    st[VPREV] = vprev
    st[LGX], st[LGY], st[LGAGE] = lgx, lgy, lgage
    st[HPREV], st[WCMD] = hprev, wcmd
    st[LPITCH], st[LROLL], st[LCUR] = lpitch, lroll, lcur
    st[HIN] = 1.0 if hin else 0.0
    st[HBLK] = 1.0 if hblk else 0.0
    st[HSIDE] = hside
    out[O_TICKS] = ticks
    out[O_CUR] = cur_sum
    out[O_OBS] = obs
    out[O_SLOPE] = ssum
    out[O_SLOPE_N] = ticks
    out[O_REACHED] = reached


@njit(cache=True)
def truth_kernel(src_xy, dst_xy, closed, elen, reps, P, H, tg, S, surf, circ, coll, road, road_cum, closed_xy,
                 n_peds, ped_lo, ped_hi, ped_lat, rng, result):
    """Simulate every edge ``reps`` times from a fresh, aligned start; fill (E, reps, 4) raw measures.

    Columns: mean min-current [A], obstacle fraction, mean |pitch|+|roll| [rad], timed out (0/1).
    """
    st = np.zeros(N_STATE)
    out = np.zeros(N_OUT)
    hit = np.zeros(int(P[N_BEAMS]), np.int8)
    no_faults = np.zeros(N_FAULT_PARAMS)  # the truth is the world's model, not a faulty sensor's
    fc = np.zeros(N_COUNTERS, np.int64)
    peds = np.zeros((n_peds, 4))
    pxy = np.zeros((n_peds, 2))
    for e in range(src_xy.shape[0]):
        for k in range(reps):
            st[:] = 0.0
            st[X] = src_xy[e, 0]
            st[Y] = src_xy[e, 1]
            st[PSI] = math.atan2(dst_xy[e, 1] - src_xy[e, 1], dst_xy[e, 0] - src_xy[e, 0])
            st[GEX] = P[GPS_SIG] * P[NOISE] * rng.normal()
            st[GEY] = P[GPS_SIG] * P[NOISE] * rng.normal()
            st[EX] = st[X] + st[GEX]
            st[EY] = st[Y] + st[GEY]
            st[MODE] = DRIVE
            st[VPREV] = P[SPEED]
            init_memory(st)
            if n_peds:
                init_pedestrians(peds, road_cum, ped_lo, ped_hi, ped_lat, rng)
                for _ in range(20):  # settle positions (pxy) before the first scan
                    _move_pedestrians(peds, road, road_cum, P[DT], pxy)
            run_leg(st, P, dst_xy[e, 0], dst_xy[e, 1], closed[e], elen[e], H, tg, S, surf, circ, coll, peds, road,
                    road_cum, closed_xy, rng, out, hit, pxy, no_faults, fc)
            n = max(out[O_TICKS], 1.0)
            result[e, k, 0] = out[O_CUR] / n
            result[e, k, 1] = out[O_OBS] / n
            result[e, k, 2] = out[O_SLOPE] / n
            result[e, k, 3] = 1.0 - out[O_REACHED]
