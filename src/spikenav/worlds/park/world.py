"""The simulated park with a Jackal-like robot: the environment the learning loop drives in.

A :class:`World` owns one ``np.random.Generator``; the layout (terrain undulations, tree
jitter) and then every sensor and motion noise are drawn from it, so the same seed gives a
bit-identical run and :meth:`World.state_dict` captures everything needed to resume one.

The robot is the shared one of :mod:`spikenav.robot` (waypoint controller, sensor guards,
measurement pipeline): the world makes the physics and the sensor readings, the robot
consumes them tick by tick inside the compiled leg kernel (:mod:`spikenav.worlds.park.leg`).

Timeout recovery: when a waypoint is not reached within ``timeout_s`` the robot is put back on
the previous waypoint (a teleport, like the authors' manual recovery); the time a drive back
would take (straight-line distance at ``speed_mps``) is added to the clock, no measures are
recorded for it, and the pedestrians do not move meanwhile.

Sensor faults (:mod:`spikenav.worlds.park.faults`) are injected where the sensors produce readings,
drawn from the same generator; each leg counts the faults injected and what the robot did
about them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from spikenav.core.layers import Calibration
from spikenav.robot import state as robot_state
from spikenav.robot.legs import N_LEG, DriveResult, LegReading
from spikenav.robot.params import RobotConfig
from spikenav.robot.status import LegStatus
from spikenav.robot.units import yaw_of, yaw_quat
from spikenav.worlds.park import indices as park_indices
from spikenav.worlds.park.calibration import CalibrationMixin
from spikenav.worlds.park.config import SURFACES, WorldConfig, WorldConfigError, WorldError
from spikenav.worlds.park.faults import N_FAULT_COUNTERS, SensorFaults, counts_dict
from spikenav.worlds.park.leg import run_leg
from spikenav.worlds.park.pedestrians import init_pedestrians, move_pedestrians
from spikenav.worlds.park.recorder import StreamRecorder
from spikenav.worlds.park.scenario import ScenarioMixin
from spikenav.worlds.park.state import StateMixin
from spikenav.worlds.park.terrain import Frame, GridFrame, build_layout
from spikenav.worlds.park.terrain_kernels import heights_at, surface_at

#: The per-leg readings (kept under the simulator's old name).
WaypointVisit = LegReading


class World(CalibrationMixin, ScenarioMixin, StateMixin):
    """A seeded park, its sensors, and the shared robot driving in it.

    Parameters
    ----------
    config : WorldConfig
    seed : int
        Seeds the one generator used for the layout and all simulation noise.
    name : str
        World name (for state dicts).
    faults : SensorFaults, optional
        Sensor faults to inject (default none).

    Raises
    ------
    WorldConfigError
        ``config`` is not a :class:`WorldConfig` (or ``faults`` not a :class:`SensorFaults`), or
        the root zones leave fewer than two waypoints.

    Notes
    -----
    Build worlds with :func:`spikenav.worlds.make_world`. After construction the robot stands
    on a random waypoint (as after :meth:`reset`).

    Examples
    --------
    >>> from spikenav.worlds import World, WorldConfig
    >>> world = World(WorldConfig.from_overrides(rows=4, cols=4, root_zones=(), n_pedestrians=0), seed=0)
    >>> world.reset(node=5)
    5
    >>> result = world.drive([5, 6, 10])
    >>> [v.node for v in result.visits], result.timed_out
    ([6, 10], False)
    >>> world.state_dict()["seed"]
    0
    """

    def __init__(self, config: WorldConfig, seed: int = 0, name: str = "park", faults: SensorFaults | None = None):
        if not isinstance(config, WorldConfig):
            raise WorldConfigError(f"config must be a WorldConfig, got {type(config).__name__}")
        self.set_faults(faults)
        self.config = config
        self.name = name
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.frame: Frame = GridFrame(config.spacing_m, config.rotation_deg)
        self.layout = build_layout(config, self.frame, self.rng)
        self.graph = config.waypoint_graph()
        if self.graph.n_nodes < 2:
            raise WorldConfigError("bad WorldConfig: root zones leave fewer than two waypoints")
        self._node_xy = np.ascontiguousarray(self.graph.xy, dtype=np.float64)
        self.robot_config = RobotConfig.from_world_config(config)
        self._P = self._params()
        self._RP = self.robot_config.vector()
        self._surf = np.ascontiguousarray([s[1:] for s in SURFACES], dtype=np.float64)
        self._W = np.zeros(park_indices.N_WSTATE)
        self._R = robot_state.new_state()
        self._L = np.zeros(N_LEG)
        self._peds = np.zeros((int(config.n_pedestrians), 4))
        self._pxy = np.zeros((int(config.n_pedestrians), 2))
        self._hit = np.zeros(int(self._P[park_indices.N_BEAMS]), np.int8)
        self._no_tape = (np.zeros((0, park_indices.N_TAPE)), np.zeros((1, 1)))
        self._obstacles: list[tuple[float, float, float, bool]] = []
        self._closed_edges: set[tuple[int, int]] = set()
        self._closed_nodes: set[int] = set()
        self._scenario_version = 0
        self._truth_cache: dict[int, dict[str, np.ndarray]] = {}
        self._calibration: dict[str, Calibration] | None = None
        #: Called with (event, data) as the robot is placed and as each leg is driven; see
        #: :class:`spikenav.worlds.park.recorder.LegTape` (None: nothing is recorded).
        self.recorder: StreamRecorder | None = None
        self.pose_quat = (0.0, 0.0, 0.0, 1.0)
        self._rebuild_scenario()
        self.robot_node = -1
        self.reset()

    # ------------------------------------------------------------------ setup
    def _params(self) -> np.ndarray:
        c = self.config
        P = np.zeros(park_indices.N_PARAMS)
        vals = {
            park_indices.DT: c.dt_s,
            park_indices.SPEED: c.speed_mps,
            park_indices.W_INPLACE: c.turn_inplace_radps,
            park_indices.R_ROBOT: c.robot_radius_m,
            park_indices.TRACK: c.track_m,
            park_indices.WHEELBASE: c.wheelbase_m,
            park_indices.MG2: c.mass_kg * 9.81 / 2,
            park_indices.I_IDLE: c.idle_current_A,
            park_indices.I_SPEED: c.speed_current_A_per_mps,
            park_indices.K_F: c.force_per_A_N,
            park_indices.REGEN: c.regen_fraction,
            park_indices.SCRUB: c.scrub_coeff,
            park_indices.GPS_SIG: c.gps_sigma_m,
            park_indices.GPS_TAU: c.gps_tau_s,
            park_indices.GPS_WHITE: c.gps_white_m,
            park_indices.GPS_PERIOD: c.gps_period_ticks,
            park_indices.IMU_HEAD: c.imu_heading_sd_rad,
            park_indices.IMU_TILT: c.imu_tilt_sd_rad,
            park_indices.LIDAR_H: c.lidar_height_m,
            park_indices.FOV_MIN: -math.radians(c.lidar_fov_deg) / 2,
            park_indices.LIDAR_STEP: math.radians(c.lidar_step_deg),
            park_indices.N_BEAMS: int(round(c.lidar_fov_deg / c.lidar_step_deg)) + 1,
            park_indices.LIDAR_NOISE: c.lidar_noise_m,
            park_indices.OBS_RANGE: c.obstacle_range_m,
            park_indices.PED_R: c.pedestrian_radius_m,
            park_indices.NOISE: 1.0,
            park_indices.CLOSE_R: 0.5 * c.spacing_m,
        }
        for k, v in vals.items():
            P[k] = v
        return P

    def _rebuild_scenario(self) -> None:
        # Placed obstacles join the trees (LiDAR-visible) or the benches (blocking only).
        vis = [(x, y, r) for x, y, r, v in self._obstacles if v]
        hid = [(x, y, r) for x, y, r, v in self._obstacles if not v]
        self._circ = np.ascontiguousarray(np.vstack([self.layout.trees, np.reshape(vis, (-1, 3))]), dtype=np.float64)
        self._coll = np.ascontiguousarray(np.vstack([self.layout.benches, np.reshape(hid, (-1, 3))]), dtype=np.float64)
        cn = sorted(self._closed_nodes)
        self._closed_xy = np.ascontiguousarray(self._node_xy[cn].reshape(-1, 2), dtype=np.float64)
        self._scenario_version += 1

    def _ped_lateral(self) -> float:
        return max(self.config.road_width_m / 2 - 0.3, 0.0)

    def set_faults(self, faults: SensorFaults | None) -> None:
        """Inject these sensor faults from now on (None: none).

        Raises
        ------
        WorldConfigError
            ``faults`` is not a :class:`SensorFaults`.
        """
        faults = SensorFaults() if faults is None else faults
        if not isinstance(faults, SensorFaults):
            raise WorldConfigError(f"faults must be a SensorFaults, got {type(faults).__name__}")
        self.faults = faults
        self._F = faults.vector()
        self._fc = np.zeros(N_FAULT_COUNTERS, np.int64)
        self._hc = np.zeros(robot_state.N_HANDLED, np.int64)

    # ------------------------------------------------------------------ properties
    @property
    def position_estimate(self) -> tuple[float, float]:
        """The robot's own (x, y) estimate: GPS fixes blended into odometry."""
        return float(self._R[robot_state.EX]), float(self._R[robot_state.EY])

    @property
    def sim_time_s(self) -> float:
        """Simulated seconds since the last :meth:`reset`."""
        return float(self._W[park_indices.T])

    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """True (x east m, y north m, heading rad CCW from east)."""
        return float(self._W[park_indices.X]), float(self._W[park_indices.Y]), float(self._W[park_indices.PSI])

    @property
    def trees(self) -> np.ndarray:
        """(n, 3) LiDAR-visible circles (x, y, radius): trees and placed visible obstacles."""
        return self._circ.copy()

    @property
    def benches(self) -> np.ndarray:
        """(m, 3) blocking circles invisible to the LiDAR: benches and placed hidden obstacles."""
        return self._coll.copy()

    def pedestrian_xy(self) -> np.ndarray:
        """(p, 2) current pedestrian positions (metres)."""
        out = np.zeros((len(self._peds), 2))
        if len(self._peds):
            tmp = self._peds.copy()
            move_pedestrians(tmp, self.layout.road, self.layout.road_cum, 0.0, out)
        return out

    def height(self, x: npt.ArrayLike, y: npt.ArrayLike) -> float | np.ndarray:
        """Terrain height (metres) at east/north positions, bilinear in the height map.

        Parameters
        ----------
        x, y : float or array_like
            Local east/north metres.

        Returns
        -------
        float or ndarray
        """
        xy = np.column_stack([np.ravel(x), np.ravel(y)]).astype(np.float64)
        h = heights_at(self.layout.heights, self.layout.tg, xy)
        return float(h[0]) if np.ndim(x) == 0 else h.reshape(np.shape(x))

    def surface(self, x: float, y: float) -> str:
        """Name of the surface at an east/north position (grass, paved, dirt, roots)."""
        return SURFACES[int(surface_at(self.layout.surface, self.layout.tg, float(x), float(y)))][0]

    def cell_xy(self, rc) -> np.ndarray:
        """East/north metres of grid coordinates ``(row, col)`` (floats allowed)."""
        return self.frame.to_xy(rc)

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, node: int | None = None) -> int:
        """Place the robot on a start waypoint and restart the clock (gymnasium style).

        Parameters
        ----------
        seed : int, optional
            Reseed the world's generator (the layout is kept).
        node : int, optional
            Start waypoint; random when omitted.

        Returns
        -------
        int
            The start node id. Scenario changes (placed obstacles, closures) are kept.
        """
        if seed is not None:
            self.rng = np.random.default_rng(int(seed))
        n = self.graph.n_nodes
        if node is None:
            node = int(self.rng.integers(n))
        node = self._check_node(node)
        W, R = self._W, self._R
        W[:] = 0.0
        R[:] = 0.0
        W[park_indices.X], W[park_indices.Y] = self._node_xy[node]
        W[park_indices.PSI] = self.rng.uniform(-math.pi, math.pi)
        W[park_indices.GEX], W[park_indices.GEY] = self.rng.normal(0.0, self.config.gps_sigma_m, 2)
        self._place(
            W[park_indices.X] + W[park_indices.GEX], W[park_indices.Y] + W[park_indices.GEY], W[park_indices.PSI]
        )
        if len(self._peds):
            lo, hi = self.config.pedestrian_speed_mps
            init_pedestrians(self._peds, self.layout.road_cum, float(lo), float(hi), self._ped_lateral(), self.rng)
        self.robot_node = node
        if self.recorder is not None:
            self.recorder("pose", self)
        return node

    def _check_node(self, node) -> int:
        try:
            node = int(node)
        except (TypeError, ValueError):
            raise WorldError(f"a waypoint is a node id, got {node!r}") from None
        if not 0 <= node < self.graph.n_nodes:
            raise WorldError(f"no waypoint {node} (the graph has {self.graph.n_nodes})")
        return node

    def _check_path(self, nodes: Sequence[int]) -> list[int]:
        """The path's node ids, checked: it starts at the robot and follows edges of the graph."""
        nodes = [self._check_node(v) for v in nodes]
        if not nodes or nodes[0] != self.robot_node:
            raise WorldError(f"a drive starts where the robot is (node {self.robot_node}), got {nodes[:1]}")
        for a, b in zip(nodes[:-1], nodes[1:]):
            lo, hi = self.graph.indptr[a], self.graph.indptr[a + 1]
            if b not in self.graph.indices[lo:hi]:
                raise WorldError(f"no edge {self.graph.cell(a)} -> {self.graph.cell(b)} in the world graph")
        return nodes

    def drive(self, nodes: Sequence[int]) -> DriveResult:
        """Drive a path waypoint to waypoint; stop at the first timeout.

        Parameters
        ----------
        nodes : sequence of int
            Node ids, ``nodes[0] == robot_node``, consecutive nodes connected in :attr:`graph`.

        Returns
        -------
        DriveResult
        """
        nodes = self._check_path(nodes)
        res = DriveResult(start_node=nodes[0], end_node=nodes[0])
        t0 = self.sim_time_s
        dt = self.config.dt_s
        rec = self.recorder
        for a, b in zip(nodes[:-1], nodes[1:]):
            tx, ty = self._node_xy[b]
            leg_len = float(np.hypot(*(self._node_xy[b] - self._node_xy[a])))
            tape, ranges = rec.tapes() if rec is not None else self._no_tape
            t_leg = self.sim_time_s
            status = run_leg(
                self._W,
                self._P,
                self._R,
                self._RP,
                self._L,
                float(tx),
                float(ty),
                (a, b) in self._closed_edges,
                leg_len,
                self.layout.heights,
                self.layout.tg,
                self.layout.surface,
                self._surf,
                self._circ,
                self._coll,
                self._peds,
                self.layout.road,
                self.layout.road_cum,
                self._closed_xy,
                self.rng,
                self._hit,
                self._pxy,
                self._F,
                self._fc,
                self._hc,
                tape,
                ranges,
            )
            visit = LegReading.from_accumulators(b, a, self._L, dt)
            visit.faults = counts_dict(self._fc, self._hc)
            res.visits.append(visit)
            if rec is not None:
                rec("leg", (self, a, b, t_leg, visit))
            if status != LegStatus.REACHED:
                res.timed_out, res.timeout_node = True, b
                self._teleport(a)
                break
            self.robot_node = b
        res.end_node = self.robot_node
        res.seconds = self.sim_time_s - t0
        return res

    def _teleport(self, node: int, add_time: bool = True) -> None:
        W = self._W
        if add_time:
            W[park_indices.T] += (
                math.hypot(W[park_indices.X] - self._node_xy[node, 0], W[park_indices.Y] - self._node_xy[node, 1])
                / self.config.speed_mps
            )
        W[park_indices.X], W[park_indices.Y] = self._node_xy[node]
        W[park_indices.VPREV] = 0.0
        self._place(
            W[park_indices.X] + W[park_indices.GEX], W[park_indices.Y] + W[park_indices.GEY], W[park_indices.PSI]
        )
        self.robot_node = node
        if self.recorder is not None:
            self.recorder("pose", self)

    def _place(self, ex: float, ey: float, heading: float) -> None:
        # The robot is told where it was put as a pose message would tell it (the heading as
        # a quaternion, read back by the robot), so a recording replays bit for bit.
        self.pose_quat = yaw_quat(heading)
        robot_state.set_pose(self._R, ex, ey, yaw_of(self.pose_quat))
