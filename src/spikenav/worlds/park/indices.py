"""Index constants of the simulator's compiled kernels.

The kernels live in :mod:`.terrain_kernels` (heights, surfaces), :mod:`.pedestrians`,
:mod:`.lidar` (ray casting) and :mod:`.leg` (one waypoint leg at 10 Hz: the world's physics and
sensors around the shared robot of :mod:`spikenav.robot`).

Frames: ``x`` east, ``y`` north (metres), heading ``psi`` counter-clockwise from east. LiDAR
beam angles are counter-clockwise from the robot's forward axis (left positive); pitch is
positive nose-up, roll positive left-side-up.
"""

from __future__ import annotations

# ---- world parameter vector indices (built by World._params); the robot has its own
# (spikenav.robot.params).
DT, SPEED, W_INPLACE, R_ROBOT, TRACK, WHEELBASE, MG2, I_IDLE, I_SPEED, K_F = range(10)
REGEN, SCRUB, GPS_SIG, GPS_TAU, GPS_WHITE, GPS_PERIOD, IMU_HEAD, IMU_TILT, LIDAR_H, FOV_MIN = range(10, 20)
LIDAR_STEP, N_BEAMS, LIDAR_NOISE, OBS_RANGE, PED_R, NOISE, CLOSE_R = range(20, 27)
N_PARAMS = 27

# ---- world state vector indices: the true pose, the GPS error, the clock, the GPS tick
# counter and the last speed (the robot's own state is spikenav.robot.state).
X, Y, PSI, GEX, GEY, T, TICK, VPREV = range(8)
N_WSTATE = 8

# ---- the saved state layout (World.state_dict "robot"): world and robot state interleaved as
# before the robot had its own package. Version 1 states had only the first 14 entries.
N_STATE = 25
N_STATE_V1 = 14

# ---- surface table columns
S_CRR, S_ROUGH, S_INOISE, S_SPEEDF = range(4)

# ---- tape columns (one row per tick when a leg is recorded, see spikenav.worlds.park.leg)
(
    TP_QX,
    TP_QY,
    TP_QZ,
    TP_QW,
    TP_SCAN,
    TP_FIX,
    TP_FX,
    TP_FY,
    TP_V,
    TP_W,
    TP_IL,
    TP_IR,
    TP_ODO,
    TP_EX,
    TP_EY,
    TP_PSIM,
    TP_X,
    TP_Y,
    TP_PSI,
) = range(19)
N_TAPE = 19
SCAN_OK, SCAN_MISSING, SCAN_ZERO = 0, 1, 2
