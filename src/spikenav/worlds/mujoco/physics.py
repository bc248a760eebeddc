"""One MuJoCo instance of the park: model from the layout, robot placement, people, stepping."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spikenav.worlds.mujoco.engine import MujocoMissingError as MujocoMissingError  # where callers met it first
from spikenav.worlds.mujoco.engine import import_mujoco
from spikenav.worlds.mujoco.sensors import Sensors, heights_at, terrain_height
from spikenav.worlds.mujoco.statics import clear_of, footprints, static_geoms
from spikenav.worlds.mujoco.vehicle import SURFACE_FRICTION, WHEELS, Jackal, scene_xml
from spikenav.worlds.park.config import WorldConfig, WorldConfigError
from spikenav.worlds.park.pedestrians import move_pedestrians

#: Settling time after the robot is put down on the terrain (not on the clock).
SETTLE_S = 0.4


@njit(cache=True)
def _wheel_setup(
    S,
    tg,
    xpos,
    bodies,
    geoms,
    dofs,
    friction,
    rr_torque,
    stall,
    no_load,
    min_frac,
    qvel,
    geom_friction,
    dof_frictionloss,
    forcerange,
):
    """Friction and rolling resistance of the surface under each wheel; the motors' torque limits."""
    ny, nx = S.shape
    for k in range(bodies.shape[0]):
        x, y = xpos[bodies[k], 0], xpos[bodies[k], 1]
        i = min(max(int(math.floor((x - tg[0]) * tg[2] + 0.5)), 0), nx - 1)
        j = min(max(int(math.floor((y - tg[1]) * tg[2] + 0.5)), 0), ny - 1)
        sid = S[j, i]
        geom_friction[geoms[k], 0] = friction[sid, 0]
        dof_frictionloss[dofs[k]] = friction[sid, 1] * rr_torque
        lim = stall * max(1.0 - abs(qvel[dofs[k]]) / no_load, min_frac)  # DC motor: less torque at speed
        forcerange[k, 0] = -lim
        forcerange[k, 1] = lim


@njit(cache=True)
def _accumulate(tau, qvel, dofs, mot, brk):
    for k in range(tau.shape[0]):
        if tau[k] * qvel[dofs[k]] >= 0.0:
            mot[k] += abs(tau[k])
        else:
            brk[k] += abs(tau[k])


def _people_init(n, road_cum, lo, hi, lateral, rng) -> np.ndarray:
    L = road_cum[-1]
    p = np.zeros((n, 4))
    for k in range(n):
        p[k] = (
            rng.random() * L,
            (2 * rng.random() - 1) * lateral,
            lo + (hi - lo) * rng.random(),
            1.0 if rng.random() < 0.5 else -1.0,
        )
    return p


@njit(cache=True)
def _people_step(peds, road, road_cum, dt, H, tg, mocap_pos, mocap_ids, pxy):
    """Walk the people ``dt`` along the road (the park's own walk, :func:`move_pedestrians`) and
    put their bodies there, standing on the terrain.
    """
    move_pedestrians(peds, road, road_cum, dt, pxy)
    for k in range(peds.shape[0]):
        i = mocap_ids[k]
        x = pxy[k, 0]
        y = pxy[k, 1]
        mocap_pos[i, 0] = x
        mocap_pos[i, 1] = y
        mocap_pos[i, 2] = terrain_height(H, tg, x, y) + 0.85


class Physics:
    """MuJoCo model + data of the park and the Jackal, its sensors and people.

    Parameters
    ----------
    config, frame, layout
        The park world's configuration, grid frame and layout.
    rng : numpy.random.Generator
        Sensor noise and people.
    obstacles, closed_edges, closed_nodes, node_xy
        The scenario: placed obstacles ``(x, y, r, visible)``, closed legs, closed waypoints.
    lidar : bool
        Publish scans.
    """

    def __init__(
        self,
        config: WorldConfig,
        frame,
        layout,
        rng,
        obstacles=(),
        closed_edges=(),
        closed_nodes=(),
        node_xy=None,
        lidar: bool = True,
        jackal: Jackal | None = None,
        friction=None,
    ):
        mujoco = import_mujoco()
        self.mj = mujoco
        self.c, self.layout, self.jackal = config, layout, jackal or Jackal()
        H, tg = layout.heights, layout.tg
        res = 1.0 / tg[2]
        ny, nx = H.shape
        hmin, hmax = float(H.min()), float(H.max())
        ez = max(hmax - hmin, 1e-3)
        rx, ry = 0.5 * (nx - 1) * res, 0.5 * (ny - 1) * res

        tree_rows, box_rows = static_geoms(config, frame, layout, obstacles, closed_edges, closed_nodes, node_xy)
        self._footprints = footprints(tree_rows, box_rows)
        self.n_people = int(config.n_pedestrians)
        xml = scene_xml(
            self.jackal,
            hfield_shape=(ny, nx),
            hfield_size=(rx, ry, ez, 1.0),
            hfield_pos=(float(tg[0]) + rx, float(tg[1]) + ry, hmin),
            trees=tree_rows,
            boxes=box_rows,
            n_people=self.n_people,
            lidar_height_m=config.lidar_height_m,
        )
        self.xml = xml
        m = mujoco.MjModel.from_xml_string(xml)
        m.hfield_data[:] = ((H - hmin) / ez).astype(np.float32).ravel()
        self.m, self.d = m, mujoco.MjData(m)
        self.n_sub = max(int(round(config.dt_s / m.opt.timestep)), 1)
        self._free = int(m.jnt_qposadr[m.joint("base").id])
        self._wheel_geoms = np.array([m.geom(n).id for n in WHEELS])
        self._wheel_bodies = np.array([m.body(n).id for n in WHEELS])
        self._wheel_dofs = np.array([m.jnt_dofadr[m.joint(n).id] for n in WHEELS])
        self._people_mocap = np.array([m.body_mocapid[m.body(f"person{k}").id] for k in range(self.n_people)], int)
        self.peds = np.zeros((self.n_people, 4))
        self.lidar = bool(lidar)
        self.sensors = Sensors(m, self.d, self.jackal, config, H, tg, rng)
        #: (sliding friction, rolling resistance coefficient) per surface id of the layout
        self._friction = np.ascontiguousarray(SURFACE_FRICTION if friction is None else friction, dtype=float)
        if self._friction.ndim != 2 or len(self._friction) <= int(layout.surface.max()):
            raise WorldConfigError("the friction table has no row for some surface of the layout")
        self._rr_torque = self.jackal.mass_kg * 9.81 / 4 * self.jackal.wheel_radius_m
        self.tick = 0
        self.tau_motoring = np.zeros(4)
        self.tau_braking = np.zeros(4)
        self._ped_lateral = max(config.road_width_m / 2 - 0.3, 0.0)

    # ------------------------------------------------------------------ robot
    def pose(self) -> tuple[float, float, float]:
        """True (x, y, heading)."""
        q = self.d.qpos[self._free : self._free + 7]
        w, x, y, z = q[3:7]
        return float(q[0]), float(q[1]), math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    def speed(self) -> float:
        """Horizontal speed of the body [m/s]."""
        return float(np.hypot(*self.d.qvel[0:2]))

    def place_robot(self, xy, psi: float) -> None:
        """Put the robot down at ``xy`` heading ``psi``, level with the terrain there, and let it settle."""
        mj, m, d = self.mj, self.m, self.d
        reach = math.hypot(0.5 * self.jackal.length_m, 0.5 * self.jackal.width_m) + 0.05
        x, y = clear_of(self._footprints, float(xy[0]), float(xy[1]), reach)
        H, tg = self.layout.heights, self.layout.tg
        a, b = 0.5 * self.jackal.wheelbase_m, 0.5 * self.jackal.track_m
        c, s = math.cos(psi), math.sin(psi)
        hf, hb, hl, hr, h0 = heights_at(
            H,
            tg,
            [(x + c * a, y + s * a), (x - c * a, y - s * a), (x - s * b, y + c * b), (x + s * b, y - c * b), (x, y)],
        )
        pitch = -math.atan2(hf - hb, 2 * a)  # MuJoCo: rotation about +y, nose-down positive
        roll = math.atan2(hl - hr, 2 * b)
        quat = np.zeros(4)
        mj.mju_euler2Quat(quat, np.array([psi, pitch, roll]), "zyx")
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qacc_warmstart[:] = 0.0
        d.ctrl[:] = 0.0
        d.qpos[self._free : self._free + 3] = (x, y, h0 + self.jackal.wheel_radius_m + 0.01)
        d.qpos[self._free + 3 : self._free + 7] = quat
        mj.mj_forward(m, d)
        mj.mj_step(m, d, int(round(SETTLE_S / m.opt.timestep)))
        self.tick = 0
        self.tau_motoring = np.abs(d.actuator_force).copy()
        self.tau_braking = np.zeros(4)

    def copy_robot_from(self, other: Physics) -> None:
        """Take over the robot and people of another instance (after the scenario was rebuilt)."""
        self.d.qpos[:] = other.d.qpos
        self.d.qvel[:] = other.d.qvel
        self.d.time = other.d.time
        self.peds = other.peds.copy()
        self.sensors.gps_err = other.sensors.gps_err.copy()
        self.tick = other.tick
        self.tau_motoring, self.tau_braking = other.tau_motoring.copy(), other.tau_braking.copy()
        self.mj.mj_forward(self.m, self.d)

    # ------------------------------------------------------------------ people
    def init_people(self, rng) -> None:
        """Random people on the road (arc position, lateral offset, speed, direction)."""
        if self.n_people:
            lo, hi = self.c.pedestrian_speed_mps
            self.peds = _people_init(self.n_people, self.layout.road_cum, float(lo), float(hi), self._ped_lateral, rng)
            self._place_people()

    def people_xy(self) -> np.ndarray:
        """(p, 2) positions of the people."""
        return self.d.mocap_pos[self._people_mocap, :2].copy()

    def _move_people(self, dt: float) -> None:
        _people_step(
            self.peds,
            self.layout.road,
            self.layout.road_cum,
            dt,
            self.layout.heights,
            self.layout.tg,
            self.d.mocap_pos,
            self._people_mocap,
            np.empty((self.peds.shape[0], 2)),
        )

    def _place_people(self) -> None:
        self._move_people(0.0)

    # ------------------------------------------------------------------ one control tick
    def sense(self, dt: float) -> list:
        """Give this tick's messages: drive feedback, IMU, a GPS fix every ``gps_period_ticks``, a scan."""
        if self.n_people:
            self._move_people(dt)
        self.mj.mj_forward(self.m, self.d)  # messages from the state as it is now (also after a resume)
        s = self.sensors
        msgs = [s.drive_feedback(self.tau_motoring, self.tau_braking, self.d.qvel), s.imu()]
        self.tick += 1
        period = int(self.c.gps_period_ticks)
        if self.tick % period == 0:
            msgs.append(s.gps(period * dt))
        if self.lidar:
            msgs.append(s.scan())
        return msgs

    def act(self, v: float, w: float, dt: float) -> None:
        """Wheel speeds for (v, w), friction of the surface under each wheel, ``dt`` of physics."""
        j, m, d = self.jackal, self.m, self.d
        half = 0.5 * j.track_m * j.slip_track_factor
        top = j.max_wheel_speed
        wl = min(max((v - w * half) / j.wheel_radius_m, -top), top)
        wr = min(max((v + w * half) / j.wheel_radius_m, -top), top)
        d.ctrl[:] = (wl, wl, wr, wr)
        _wheel_setup(
            self.layout.surface,
            self.layout.tg,
            d.xpos,
            self._wheel_bodies,
            self._wheel_geoms,
            self._wheel_dofs,
            self._friction,
            self._rr_torque,
            j.stall_torque_Nm,
            j.no_load_speed,
            j.min_torque_fraction,
            d.qvel,
            m.geom_friction,
            m.dof_frictionloss,
            m.actuator_forcerange,
        )
        # the drivers' current readings average the torque over the tick
        mot, brk = self.tau_motoring, self.tau_braking
        mot[:] = 0.0
        brk[:] = 0.0
        for _ in range(self.n_sub):
            self.mj.mj_step(m, d)
            _accumulate(d.actuator_force, d.qvel, self._wheel_dofs, mot, brk)
        mot /= self.n_sub
        brk /= self.n_sub

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        """JSON-friendly full integration state, people and sensor state."""
        mj = self.mj
        sig = mj.mjtState.mjSTATE_INTEGRATION
        buf = np.zeros(mj.mj_stateSize(self.m, sig))
        mj.mj_getState(self.m, self.d, buf, sig)
        return {
            "integration": buf.tolist(),
            "people": self.peds.tolist(),
            "gps_err": self.sensors.gps_err.tolist(),
            "tick": int(self.tick),
            "tau": [self.tau_motoring.tolist(), self.tau_braking.tolist()],
        }

    def load_state(self, st: dict) -> None:
        """Restore a state made by :meth:`state` (integration state, people, GPS error, tick, torques).

        Raises
        ------
        WorldConfigError
            If the integration state does not have this world's size.
        """
        mj = self.mj
        sig = mj.mjtState.mjSTATE_INTEGRATION
        buf = np.asarray(st["integration"], float)
        if buf.shape != (mj.mj_stateSize(self.m, sig),):
            raise WorldConfigError("mujoco state has the wrong size for this world")
        mj.mj_setState(self.m, self.d, buf, sig)
        self.peds = np.asarray(st["people"], float).reshape(self.n_people, 4)
        self.sensors.gps_err = np.asarray(st["gps_err"], float).reshape(2)
        self.tick = int(st["tick"])
        self.tau_motoring, self.tau_braking = (np.asarray(t, float).reshape(4) for t in st["tau"])
        mj.mj_forward(self.m, self.d)
