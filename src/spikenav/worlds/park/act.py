"""The world's half of a tick after the robot's command: motion, collisions, driver currents, odometry."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spikenav.robot.sensing import wrap
from spikenav.worlds.park.faults import (
    C_CURRENT_SPIKE,
    F_CURRENT_SPIKE,
    F_CURRENT_SPIKE_A,
)
from spikenav.worlds.park.indices import (
    CLOSE_R,
    DT,
    I_IDLE,
    I_SPEED,
    K_F,
    MG2,
    NOISE,
    PSI,
    R_ROBOT,
    REGEN,
    S_CRR,
    S_INOISE,
    S_ROUGH,
    S_SPEEDF,
    SCRUB,
    TRACK,
    VPREV,
    W_INPLACE,
    X,
    Y,
)
from spikenav.worlds.park.tick import (
    TV_C,
    TV_IL,
    TV_IR,
    TV_ODO,
    TV_PITCH_T,
    TV_S,
    TV_SID,
    random_sign,
)


@njit(cache=True)
def act_tick(W, P, v, w, surf, circ, coll, closed_xy, leg_closed, leg_len, tx, ty, rng, F, fc, TV):
    """The world's half of a tick after the command (v, w): motion, collisions, currents, odometry.

    Moves the true pose in ``W``; writes the driver currents (``TV_IL, TV_IR``) and the wheel
    speed (``TV_ODO``) into ``TV``. ``leg_closed`` (a barrier halfway to (tx, ty), ``leg_len``
    from the leg's start) stops the robot before the target.

    One compiled function although long: it runs every tick of every leg, and its random draws
    (slip, currents, spikes) must stay in this one order (same seed, same run).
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
        spike = F[F_CURRENT_SPIKE_A] * random_sign(rng)
        i_l += spike  # a spike on the bridge's reading: both drivers' values move
        i_r += spike
        fc[C_CURRENT_SPIKE] += 1
    # -- wheel odometry (the wheels stall against a bench, spin in roots)
    TV[TV_IL] = float(np.float32(i_l))  # jackal_msgs/DriveFeedback.current is a float32
    TV[TV_IR] = float(np.float32(i_r))
    TV[TV_ODO] = 0.0 if stall else v
    W[VPREV] = va
