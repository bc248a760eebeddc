"""``--world mujoco``: the park's layout, the Jackal on MuJoCo, the same controller and measures.

The layout (terrain, surfaces, trees, benches, people on the road, root zones) is the park
world's, from the same seed; the terrain becomes a MuJoCo heightfield, trees tall cylinders,
benches low boxes under the scan plane. Each 10 Hz control tick: people move, the sensors
publish messages (:mod:`.sensors`), the controller reads them and commands (v, w), the wheel
speeds follow through the velocity actuators for 25 physics steps of 4 ms. Current draw,
slope readings and blocking all come out of the physics.

Timeout recovery is the park world's: the robot is carried back to the previous waypoint and
the drive-back time is added to the clock.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..config import SURFACES, WorldConfig, WorldConfigError, WorldError
from ..faults import SensorFaults
from ..aldrich_world import AldrichWorld
from ..world import DriveResult, WaypointVisit, World
from .controller import WaypointController
from .physics import Physics, hfield_shape_for
from .vehicle import SURFACE_FRICTION

#: The twin's one sliding friction (grass-like); its rolling resistance is per cell.
TWIN_FRICTION = 0.75
ROOTS_ID = 3

_STATE_VERSION = 1


class MujocoWorld(World):
    """The park on MuJoCo (see the module notes). Build it with ``make_world("mujoco", ...)``.

    Parameters
    ----------
    config : WorldConfig
    seed : int
    name : str
    faults : SensorFaults, optional
        Not modelled on this world: any fault rate raises :class:`WorldConfigError`.
    lidar : bool
        Cast the LiDAR scan (False: no scan, nothing in view; for speed comparisons).
    """

    def __init__(self, config: WorldConfig, seed: int = 0, name: str = "mujoco", faults: SensorFaults | None = None,
                 lidar: bool = True):
        if faults is not None and faults != SensorFaults():
            raise WorldConfigError("the mujoco world injects no sensor faults; run without --faults")
        hfield_shape_for(config)  # refuses a heightfield too large before anything is allocated
        self._lidar_on = bool(lidar)
        self._phys: Physics | None = None
        self._clock = 0.0
        super().__init__(config, seed=seed, name=name, faults=None)

    # ------------------------------------------------------------------ scenario -> physics
    def _rebuild_scenario(self) -> None:
        super()._rebuild_scenario()
        old = self._phys
        self._phys = self._physics(self.rng)
        if old is not None:
            self._phys.copy_robot_from(old)
        self._ctl = getattr(self, "_ctl", None) or WaypointController(self.config, self._phys.jackal.wheel_radius_m)

    def _friction_table(self):
        """(sliding friction, rolling resistance) per surface id; None: the park's surfaces."""
        return None

    def _physics(self, rng) -> Physics:
        return Physics(self.config, self.frame, self.layout, rng, obstacles=self._obstacles,
                       closed_edges=self._closed_edges, closed_nodes=self._closed_nodes, node_xy=self._node_xy,
                       lidar=self._lidar_on, friction=self._friction_table())

    def close_edge(self, i: int, j: int, both: bool = True) -> None:
        """Put a low barrier across the middle of the leg ``i -> j`` (blocks both ways).

        Raises
        ------
        WorldError
            ``both=False``: a physical barrier cannot be one-way.
        """
        if not both:
            raise WorldError("the mujoco world closes legs with a physical barrier, which blocks both ways")
        super().close_edge(i, j, both=True)

    # ------------------------------------------------------------------ properties
    @property
    def physics(self) -> Physics:
        """The MuJoCo model, data and sensors."""
        return self._phys

    @property
    def position_estimate(self) -> tuple[float, float]:
        return float(self._ctl.ex), float(self._ctl.ey)

    @property
    def sim_time_s(self) -> float:
        return float(self._clock)

    @property
    def robot_pose(self) -> tuple[float, float, float]:
        return self._phys.pose()

    def pedestrian_xy(self) -> np.ndarray:
        return self._phys.people_xy()

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, node: int | None = None) -> int:
        if seed is not None:
            self.rng = np.random.default_rng(int(seed))
            self._phys.sensors.rng = self.rng
        if node is None:
            node = int(self.rng.integers(self.graph.n_nodes))
        node = self._check_node(node)
        psi = self.rng.uniform(-math.pi, math.pi)
        self._phys.sensors.rng = self.rng
        self._phys.place_robot(self._node_xy[node], psi)
        self._phys.sensors.reset_gps()
        self._phys.init_people(self.rng)
        x, y, _ = self._phys.pose()
        self._ctl.reset(x + self._phys.sensors.gps_err[0], y + self._phys.sensors.gps_err[1])
        self._clock = 0.0
        self.robot_node = node
        return node

    def drive(self, nodes: Sequence[int]) -> DriveResult:
        nodes = [self._check_node(v) for v in nodes]
        if not nodes or nodes[0] != self.robot_node:
            raise WorldError(f"a drive starts where the robot is (node {self.robot_node}), got {nodes[:1]}")
        for a, b in zip(nodes[:-1], nodes[1:]):
            lo, hi = self.graph.indptr[a], self.graph.indptr[a + 1]
            if b not in self.graph.indices[lo:hi]:
                raise WorldError(f"no edge {self.graph.cell(a)} -> {self.graph.cell(b)} in the world graph")
        res = DriveResult(start_node=nodes[0], end_node=nodes[0])
        t0 = self._clock
        for a, b in zip(nodes[:-1], nodes[1:]):
            visit = self._leg(a, b)
            res.visits.append(visit)
            if not visit.reached:
                res.timed_out, res.timeout_node = True, b
                self._teleport(a)
                break
            self.robot_node = b
        res.end_node = self.robot_node
        res.seconds = self._clock - t0
        return res

    def _leg(self, a: int, b: int, phys: Physics | None = None, ctl: WaypointController | None = None) -> WaypointVisit:
        phys = phys or self._phys
        ctl = ctl or self._ctl
        c = self.config
        tx, ty = self._node_xy[b]
        leg = ctl.start_leg(tx, ty)
        dt = c.dt_s
        max_ticks = int(round(c.timeout_s / dt))
        reached = False
        for _ in range(max_ticks):
            for msg in phys.sense(dt):
                ctl.on_message(msg) if hasattr(ctl, "on_message") else _dispatch(ctl, msg)
            v, w = ctl.step(dt)
            phys.act(v, w, dt)
            if phys is self._phys:
                self._clock += dt
            if ctl.reached():
                reached = True
                break
        n = max(leg.ticks, 1)
        nan = float("nan")
        return WaypointVisit(
            node=int(b), from_node=int(a), seconds=leg.ticks * dt, ticks=leg.ticks,
            current_mean_A=leg.current_sum / n if leg.ticks else nan, charge_As=leg.current_sum * dt,
            obstacle_ticks=leg.obstacle_ticks, obstacle_fraction=leg.obstacle_ticks / n if leg.ticks else nan,
            slope_mean_rad=leg.slope_sum / n if leg.ticks else nan, slope_sum_rad=leg.slope_sum,
            slope_readings=leg.ticks, reached=reached, faults={},
        )

    def _teleport(self, node: int, add_time: bool = True) -> None:
        x, y, psi = self._phys.pose()
        if add_time:
            self._clock += math.hypot(x - self._node_xy[node, 0], y - self._node_xy[node, 1]) / self.config.speed_mps
        self._phys.place_robot(self._node_xy[node], psi)
        x, y, _ = self._phys.pose()
        self._ctl.reset(x + self._phys.sensors.gps_err[0], y + self._phys.sensors.gps_err[1])
        self.robot_node = node

    # ------------------------------------------------------------------ truth
    def truth_raw(self) -> dict[str, np.ndarray]:
        """Per-edge expected raw measures, each edge driven on MuJoCo from its aligned source.

        Like the park world's: ``truth_repeats`` drives per directed edge, fresh GPS errors and
        people, on a separate physics instance and a generator derived from the seed, so the
        world's own state and stream are untouched.
        """
        key = self._scenario_version
        if key not in self._truth_cache:
            g = self.graph
            reps = int(self.config.truth_repeats)
            trng = np.random.default_rng([self.seed, 0x7275])
            phys = self._physics(trng)
            ctl = WaypointController(self.config, phys.jackal.wheel_radius_m)
            result = np.zeros((g.n_edges, reps, 4))
            for e, (a, b) in enumerate(zip(g.edge_src, g.edge_dst)):
                pa, pb = self._node_xy[a], self._node_xy[b]
                for k in range(reps):
                    phys.place_robot(pa, math.atan2(pb[1] - pa[1], pb[0] - pa[0]))
                    phys.sensors.reset_gps()
                    phys.init_people(trng)
                    x, y, _ = phys.pose()
                    ctl.reset(x + phys.sensors.gps_err[0], y + phys.sensors.gps_err[1])
                    ctl.rotate = False
                    v = self._leg(int(a), int(b), phys, ctl)
                    result[e, k] = (v.current_mean_A, v.obstacle_fraction, v.slope_mean_rad, 0.0 if v.reached else 1.0)
            m = result.mean(axis=1)
            raw = {"current": m[:, 0], "obstacle": m[:, 1], "slope": m[:, 2], "timeout": m[:, 3]}
            for arr in raw.values():
                arr.setflags(write=False)
            self._truth_cache = {key: raw}
        return self._truth_cache[key]

    # ------------------------------------------------------------------ checkpointing
    def state_dict(self) -> dict:
        d = super().state_dict()
        d["mujoco"] = {"version": _STATE_VERSION, "clock": self._clock, "physics": self._phys.state(),
                       "controller": {k: v for k, v in vars(self._ctl).items()
                                      if isinstance(v, (int, float, bool)) and k not in ("r", "win", "avoid_ticks")}}
        return d

    def load_state_dict(self, d: dict) -> None:
        try:
            mj = d["mujoco"]
            if mj["version"] != _STATE_VERSION:
                raise WorldError(f"unsupported mujoco world state version {mj['version']!r}")
        except (KeyError, TypeError):
            raise WorldError("malformed world state: no mujoco section") from None
        super().load_state_dict(d)  # rng, scenario (rebuilds the physics), calibration
        self._phys.sensors.rng = self.rng
        try:
            self._phys.load_state(mj["physics"])
            for k, v in mj["controller"].items():
                setattr(self._ctl, k, v)
            self._clock = float(mj["clock"])
        except (KeyError, TypeError, ValueError) as exc:
            raise WorldError(f"malformed mujoco world state: {exc}") from None


class MujocoAldrichWorld(MujocoWorld, AldrichWorld):
    """The Aldrich Park twin (:class:`~spikenav.world.aldrich.TwinSpec`) on MuJoCo.

    The twin's terrain becomes the heightfield, its trees and benches geoms, its walkway the
    people's; every waypoint cell has the twin's fitted rolling resistance (one sliding
    friction everywhere, as the paper found similar current on every surface). Calibration
    uses the twin's band, as ``--world aldrich`` does.
    """

    def __init__(self, spec, config: WorldConfig, seed: int = 0, name: str = "mujoco-aldrich", lidar: bool = True):
        self._lidar_on = bool(lidar)
        self._phys = None
        self._clock = 0.0
        AldrichWorld.__init__(self, spec, config, seed=seed, name=name, faults=None)

    def _friction_table(self):
        crr = np.asarray(self.spec.cell_crr, float)
        mu = np.full(len(crr), TWIN_FRICTION)
        mu[-1] = SURFACE_FRICTION[ROOTS_ID][0]
        return np.column_stack([mu, crr])


def _dispatch(ctl, msg) -> None:
    from .sensors import DriveFeedback, Imu, LaserScan, NavSatFix

    if isinstance(msg, Imu):
        ctl.on_imu(msg)
    elif isinstance(msg, DriveFeedback):
        ctl.on_feedback(msg)
    elif isinstance(msg, NavSatFix):
        ctl.on_gps(msg)
    elif isinstance(msg, LaserScan):
        ctl.on_scan(msg)


def surface_names() -> list[str]:
    """Surface names in id order."""
    return [s[0] for s in SURFACES]
