"""The vector ``TV`` of per-tick values the world's two halves of a tick share.

:func:`~spikenav.worlds.park.sense.sense_tick` fills it before the robot's command (heading,
surface, grade, the IMU, scan and fix readings); :func:`~spikenav.worlds.park.act.act_tick`
reads it and adds the driver currents and wheel speed after. The ROS simulator
(:mod:`spikenav.ros.ros1.simworld`) runs the two halves with the command from ROS in between.
"""

from __future__ import annotations

from numba import njit

# ---- per-tick values the world's two halves share (vector ``TV`` of sense_tick / act_tick)
# (leg.py and sense.py import the slots they use by name: lists of names, not logic, not shared)
(
    TV_C,
    TV_S,
    TV_SID,
    TV_PITCH_T,
    TV_PM,
    TV_RM,
    TV_PSIM,
    TV_SCAN,
    TV_FIX,
    TV_FX,
    TV_FY,
    TV_IL,
    TV_IR,
    TV_ODO,
    TV_QX,
    TV_QY,
    TV_QZ,
    TV_QW,
) = range(18)
N_TV = 18


@njit(cache=True)
def random_sign(rng):
    """-1 or +1, equally likely (the direction of an injected spike)."""
    return 1.0 if rng.random() < 0.5 else -1.0
