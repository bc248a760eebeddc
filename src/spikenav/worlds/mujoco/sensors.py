"""The robot's sensors on MuJoCo: physics state in, timestamped messages out (all in one place).

Each message mirrors the ROS message the real Jackal publishes:

* :class:`DriveFeedback` (``jackal_msgs/DriveFeedback``): per side, the motor current from the
  actuator torques of that side's two wheels through the motor constant, plus the no-load
  current, and the measured wheel speed;
* :class:`Imu` (``sensor_msgs/Imu``): orientation, angular velocity and linear acceleration
  of the body (MuJoCo's framequat, gyro and accelerometer sensors at the IMU site) with
  white noise;
* :class:`NavSatFix` (``sensor_msgs/NavSatFix``, in local east/north metres): the body
  position plus a slowly wandering error (1.2 m read as 2 sd per axis, Gauss-Markov) and a
  little white noise;
* :class:`LaserScan` (``sensor_msgs/LaserScan``): 270 deg at 0.5 deg. Rays are cast with
  ``mj_multiRay`` against the obstacle geom groups only (trees, benches, people); the ground
  returns of the tilted scan plane come from the terrain function (bilinear heights, what the
  heightfield is made of), which is ~60x cheaper than casting against the heightfield.

All noise comes from the world's one ``np.random.Generator``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from spikenav.robot.units import fix_mm
from spikenav.worlds.mujoco.engine import import_mujoco
from spikenav.worlds.mujoco.vehicle import G_GROUND, G_PEOPLE, G_STATIC, Jackal


@dataclass(frozen=True)
class DriveFeedback:
    """Per-side motor readings (left, right), like ``jackal_msgs/DriveFeedback``."""

    stamp: float
    current_A: tuple[float, float]
    measured_velocity: tuple[float, float]  # wheel angular speed [rad/s]


@dataclass(frozen=True)
class Imu:
    """``sensor_msgs/Imu``: orientation (w, x, y, z), angular velocity [rad/s], acceleration [m/s^2]."""

    stamp: float
    orientation: tuple[float, float, float, float]
    angular_velocity: tuple[float, float, float]
    linear_acceleration: tuple[float, float, float]


@dataclass(frozen=True)
class NavSatFix:
    """A GPS fix in local east/north metres (NaN when there is no fix)."""

    stamp: float
    east_m: float
    north_m: float


@dataclass(frozen=True)
class LaserScan:
    """``sensor_msgs/LaserScan``: ranges counter-clockwise from ``angle_min``; ``inf`` = no return."""

    stamp: float
    angle_min: float
    angle_increment: float
    range_max: float
    ranges: np.ndarray


@njit(cache=True)
def terrain_height(H, tg, x, y):
    """Height of the terrain grid ``H`` (origin and 1/resolution ``tg``) at (x, y), bilinear, clamped at the edges."""
    fx = (x - tg[0]) * tg[2]
    fy = (y - tg[1]) * tg[2]
    ny, nx = H.shape
    i = min(max(int(math.floor(fx)), 0), nx - 2)
    j = min(max(int(math.floor(fy)), 0), ny - 2)
    tx = min(max(fx - i, 0.0), 1.0)
    ty = min(max(fy - j, 0.0), 1.0)
    return (H[j, i] * (1.0 - tx) + H[j, i + 1] * tx) * (1.0 - ty) + (
        H[j + 1, i] * (1.0 - tx) + H[j + 1, i + 1] * tx
    ) * ty


_BLOCK = 8  # samples per side of a block of the max-pooled height grid


def block_max(H) -> np.ndarray:
    """Max-pooled heights over blocks of ``_BLOCK`` x ``_BLOCK`` samples (edges overlap by one)."""
    ny, nx = H.shape
    by, bx = -(-ny // _BLOCK), -(-nx // _BLOCK)
    out = np.empty((by, bx))
    for j in range(by):
        for i in range(bx):
            out[j, i] = H[j * _BLOCK : (j + 1) * _BLOCK + 1, i * _BLOCK : (i + 1) * _BLOCK + 1].max()
    return out


@njit(cache=True)
def ground_ranges(H, tg, p, vec, rmax, max_slope, out, HB):
    """Range along each unit ray ``vec[k]`` from ``p`` to where it meets the terrain (``inf`` beyond ``rmax``).

    A ray whose lowest point within ``rmax`` stays above the highest ground around (``HB``,
    max-pooled heights) cannot meet it. Otherwise sphere tracing on the height function: the
    gap between ray and ground shrinks by at most ``|vz| + max_slope`` per metre, so the ray
    jumps ahead by the gap over that rate (at least 5 cm), then bisects to 1 cm once under.
    """
    n = vec.shape[0]
    by, bx = HB.shape
    i0 = min(max(int(math.floor((p[0] - rmax - tg[0]) * tg[2])) // _BLOCK, 0), bx - 1)
    i1 = min(max(int(math.floor((p[0] + rmax - tg[0]) * tg[2])) // _BLOCK, 0), bx - 1)
    j0 = min(max(int(math.floor((p[1] - rmax - tg[1]) * tg[2])) // _BLOCK, 0), by - 1)
    j1 = min(max(int(math.floor((p[1] + rmax - tg[1]) * tg[2])) // _BLOCK, 0), by - 1)
    hmax = -np.inf
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            hmax = max(hmax, HB[j, i])
    for k in range(n):
        out[k] = np.inf
        vx, vy, vz = vec[k, 0], vec[k, 1], vec[k, 2]
        if p[2] + min(0.0, vz * rmax) > hmax:
            continue
        rate = abs(vz) + max_slope * math.sqrt(vx * vx + vy * vy) + 1e-9
        r0 = 0.0
        r = 0.0
        while r <= rmax:
            gap = p[2] + r * vz - terrain_height(H, tg, p[0] + r * vx, p[1] + r * vy)
            if gap <= 0.0:
                lo, hi = r0, r
                while hi - lo > 0.01:
                    mid = 0.5 * (lo + hi)
                    if p[2] + mid * vz <= terrain_height(H, tg, p[0] + mid * vx, p[1] + mid * vy):
                        hi = mid
                    else:
                        lo = mid
                out[k] = hi
                break
            r0 = r
            r += max(gap / rate, 0.05)


def max_slope(H, res: float) -> float:
    """Largest terrain gradient between neighbouring samples (rise over run)."""
    if min(H.shape) < 2:
        return 0.0
    gx = np.abs(np.diff(H, axis=1)).max() / res
    gy = np.abs(np.diff(H, axis=0)).max() / res
    return float(math.hypot(gx, gy))


def heights_at(H, tg, xy) -> np.ndarray:
    """Bilinear terrain heights at (n, 2) points."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return np.array([terrain_height(H, tg, float(x), float(y)) for x, y in xy])


class Sensors:
    """Reads a MuJoCo model/data pair into messages.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    jackal : Jackal
    config : spikenav.worlds.WorldConfig
        Noise levels, LiDAR geometry, GPS error model.
    heights, tg : ndarray
        Terrain function (height grid and its x0, y0, 1/res), for the scan's ground returns.
    rng : numpy.random.Generator
    """

    def __init__(
        self,
        model,
        data,
        jackal: Jackal,
        config,
        heights,
        tg,
        rng,
        range_max_m: float = 10.0,
        rays_on_heightfield: bool = False,
    ):
        self._mj = import_mujoco()
        self.m, self.d, self.j, self.c, self.H, self.tg, self.rng = model, data, jackal, config, heights, tg, rng
        self.range_max = float(range_max_m)
        n = int(round(config.lidar_fov_deg / config.lidar_step_deg)) + 1
        self.angle_min = -math.radians(config.lidar_fov_deg) / 2
        self.angle_inc = math.radians(config.lidar_step_deg)
        a = self.angle_min + self.angle_inc * np.arange(n)
        self._local = np.column_stack([np.cos(a), np.sin(a), np.zeros(n)])
        self._vec = np.zeros((n, 3))
        self._gid = np.zeros(n, np.int32)
        self._dist = np.zeros(n)
        self._ground = np.zeros(n)
        groups = np.zeros(6, np.uint8)
        groups[G_STATIC] = groups[G_PEOPLE] = 1
        self._groups = groups
        self.rays_on_heightfield = False
        self.cast_on_heightfield(rays_on_heightfield)
        self._max_slope = max_slope(heights, 1.0 / tg[2])
        self._hb = block_max(heights)
        self.bind(model, data)
        # GPS error state (Gauss-Markov per axis)
        self.gps_err = np.zeros(2)

    def cast_on_heightfield(self, on: bool = True) -> None:
        """The slow way, for comparison: cast every ray against the heightfield too (no terrain function)."""
        self.rays_on_heightfield = bool(on)
        self._groups[G_GROUND] = 1 if on else 0

    def bind(self, model, data) -> None:
        """Point at a (re)built model and its data."""
        self.m, self.d = model, data
        self._base = model.body("base").id
        self._lidar = model.site("lidar").id
        self._sadr = {n: int(model.sensor_adr[model.sensor(n).id]) for n in ("imu_quat", "imu_gyro", "imu_acc", "pos")}
        gg = model.geom_group
        self._obs_geoms = np.flatnonzero(self._groups[gg] > 0).astype(np.int64)
        self._obs_rbound = np.asarray(model.geom_rbound[self._obs_geoms], float)
        self._dofs = [
            int(model.jnt_dofadr[model.joint(n).id]) for n in ("front_left", "rear_left", "front_right", "rear_right")
        ]

    def reset_gps(self) -> None:
        """Draw a fresh GPS error (after a reset)."""
        self.gps_err = self.rng.normal(0.0, self.c.gps_sigma_m, 2)

    # ------------------------------------------------------------------ messages
    def drive_feedback(self, tau_motoring, tau_braking, qvel) -> DriveFeedback:
        """Per-side current from the wheels' mean motoring and braking torques over the tick.

        ``current = no_load + (motoring + regen_fraction * braking) / torque_per_A`` for the
        two wheels of a side (one motor drives both); wheels in actuator order (left, right).
        """
        j, q, dofs = self.j, qvel, self._dofs
        i0, kt, rf = j.no_load_current_A, j.torque_per_A, j.regen_fraction
        left = i0 + (tau_motoring[0] + tau_motoring[1] + rf * (tau_braking[0] + tau_braking[1])) / kt
        right = i0 + (tau_motoring[2] + tau_motoring[3] + rf * (tau_braking[2] + tau_braking[3])) / kt
        return DriveFeedback(
            float(self.d.time),
            (float(left), float(right)),
            (0.5 * float(q[dofs[0]] + q[dofs[1]]), 0.5 * float(q[dofs[2]] + q[dofs[3]])),
        )

    def imu(self) -> Imu:
        """Body orientation, rates and acceleration with white noise (heading sd, tilt sd of the config)."""
        s, a, c = self._sadr, self.d.sensordata, self.c
        n = self.rng.normal(size=9)
        q = a[s["imu_quat"] : s["imu_quat"] + 4]
        roll, pitch, yaw = quat_to_rpy(q)
        roll += c.imu_tilt_sd_rad * n[0]
        pitch += c.imu_tilt_sd_rad * n[1]
        yaw += c.imu_heading_sd_rad * n[2]
        g = a[s["imu_gyro"] : s["imu_gyro"] + 3]
        ac = a[s["imu_acc"] : s["imu_acc"] + 3]
        return Imu(
            float(self.d.time),
            tuple(rpy_to_quat(roll, pitch, yaw).tolist()),
            (float(g[0] + 0.005 * n[3]), float(g[1] + 0.005 * n[4]), float(g[2] + 0.005 * n[5])),
            (float(ac[0] + 0.05 * n[6]), float(ac[1] + 0.05 * n[7]), float(ac[2] + 0.05 * n[8])),
        )

    def gps(self, dt_since_last: float) -> NavSatFix:
        """Body position plus the wandering error and white noise."""
        c, rng = self.c, self.rng
        ph = math.exp(-dt_since_last / c.gps_tau_s)
        q = c.gps_sigma_m * math.sqrt(1.0 - ph * ph)
        n = rng.normal(size=4)
        self.gps_err = self.gps_err * ph + q * n[:2]
        p = self.d.sensordata[self._sadr["pos"] : self._sadr["pos"] + 2]
        # the receiver reports millimetres, as in every world (robot.units.fix_mm)
        return NavSatFix(
            float(self.d.time),
            float(fix_mm(p[0] + self.gps_err[0] + c.gps_white_m * n[2])),
            float(fix_mm(p[1] + self.gps_err[1] + c.gps_white_m * n[3])),
        )

    def scan(self) -> LaserScan:
        """One 270 deg scan: obstacle rays by ``mj_multiRay``, ground returns from the terrain function.

        The rays are cast only when an obstacle geom's bounding sphere comes within range
        (the same answer: a ray cannot hit a geom out of range), the noise is added to
        the returns, and a return beyond the range is no return.
        """
        d = self.d
        R = d.site_xmat[self._lidar].reshape(3, 3)
        p = d.site_xpos[self._lidar].copy()
        np.matmul(self._local, R.T, out=self._vec)
        n = len(self._dist)
        if self.rays_on_heightfield or _any_within(d.geom_xpos, self._obs_geoms, self._obs_rbound, p, self.range_max):
            self._mj.mj_multiRay(
                self.m,
                d,
                p,
                self._vec.reshape(-1),
                self._groups,
                1,
                self._base,
                self._gid,
                self._dist,
                None,
                n,
                self.range_max,
            )
        else:
            self._dist[:] = -1.0
        if self.rays_on_heightfield:
            self._ground[:] = np.inf
        else:
            ground_ranges(self.H, self.tg, p, self._vec, self.range_max, self._max_slope, self._ground, self._hb)
        ranges = np.empty(n)
        _combine(self._dist, self._ground, self.rng.normal(size=n), self.c.lidar_noise_m, self.range_max, ranges)
        return LaserScan(float(d.time), self.angle_min, self.angle_inc, self.range_max, ranges)


@njit(cache=True)
def _any_within(xpos, ids, rbound, p, rmax):
    for k in range(ids.shape[0]):
        g = ids[k]
        dx = xpos[g, 0] - p[0]
        dy = xpos[g, 1] - p[1]
        r = rmax + rbound[k]
        if dx * dx + dy * dy <= r * r:
            return True
    return False


@njit(cache=True)
def _combine(dist, ground, noise, sd, rmax, out):
    for k in range(dist.shape[0]):
        r = ground[k]
        if dist[k] >= 0.0 and dist[k] < r:
            r = dist[k]
        r += sd * noise[k]
        out[k] = r if r <= rmax else np.inf


def quat_to_rpy(q) -> tuple[float, float, float]:
    """(w, x, y, z) -> roll, pitch, yaw (ZYX); pitch positive nose-down as ROS (REP 103)."""
    w, x, y, z = (float(v) for v in q)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def rpy_to_quat(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """roll, pitch, yaw (ZYX) -> (w, x, y, z)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )
