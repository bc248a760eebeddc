"""The simulated park with a Jackal-like robot: the environment the learning loop drives in.

A :class:`World` owns one ``np.random.Generator``; the layout (terrain undulations, tree
jitter) and then every sensor and motion noise are drawn from it, so the same seed gives a
bit-identical run and :meth:`World.state_dict` captures everything needed to resume one.

Timeout recovery: when a waypoint is not reached within ``timeout_s`` the robot is put back on
the previous waypoint (a teleport, like the authors' manual recovery); the time a drive back
would take (straight-line distance at ``speed_mps``) is added to the clock, no measures are
recorded for it, and the pedestrians do not move meanwhile.

Sensor faults (:mod:`spikenav.world.faults`) are injected where the sensors produce readings,
drawn from the same generator; each :class:`WaypointVisit` counts the faults of its leg and
what the robot did about them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Sequence

import numpy as np

from ..graph import WaypointGraph
from ..layers import COST_MAX, COST_MIN, Calibration
from . import kernels as K
from .config import SURFACES, WorldConfig, WorldConfigError, WorldError
from .faults import N_COUNTERS, SensorFaults, add_counts, counts_dict
from .terrain import GridFrame, build_layout

#: Version 2 added the robot's reading memory to the robot state and the fault settings;
#: version 1 states still load (the memory starts from the pose, as after a reset).
_STATE_VERSION = 2


@dataclass
class WaypointVisit:
    """Raw measures collected while driving to one waypoint (before calibration).

    Attributes
    ----------
    node, from_node : int
        Waypoint entered and the waypoint the leg started from.
    seconds : float
        Simulated time of the leg (``ticks * dt``).
    ticks : int
        Control ticks (10 Hz by default).
    current_mean_A : float
        Mean of ``min(left, right)`` motor current over the ticks.
    charge_As : float
        Sum of ``min(left, right) * dt``.
    obstacle_ticks : int
        Ticks with an obstacle (a run of LiDAR returns under the threshold) in view.
    obstacle_fraction : float
        ``obstacle_ticks / ticks``.
    slope_mean_rad, slope_sum_rad : float
        Mean and sum of ``|pitch| + |roll|`` IMU readings.
    slope_readings : int
        Number of IMU readings summed.
    reached : bool
        False when the leg timed out (the measures cover the ticks spent).
    faults : dict
        Sensor faults injected on this leg and readings the robot held or rejected, by name
        (:data:`spikenav.world.faults.COUNTERS`).
    """

    node: int
    from_node: int
    seconds: float
    ticks: int
    current_mean_A: float
    charge_As: float
    obstacle_ticks: int
    obstacle_fraction: float
    slope_mean_rad: float
    slope_sum_rad: float
    slope_readings: int
    reached: bool
    faults: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain dict of the fields."""
        return asdict(self)


@dataclass
class DriveResult:
    """Outcome of :meth:`World.drive`.

    Attributes
    ----------
    visits : list of WaypointVisit
        One per waypoint entered (attempted), in order, not including the start.
    timed_out : bool
        True when a waypoint was not reached in time; the drive stopped there.
    timeout_node : int or None
        The waypoint that was not reached.
    end_node : int
        Where the robot is now (the previous waypoint after a timeout).
    seconds : float
        Simulated seconds spent, including the drive back after a timeout.
    start_node : int
        Where the drive began.
    """

    visits: list[WaypointVisit] = field(default_factory=list)
    timed_out: bool = False
    timeout_node: int | None = None
    end_node: int = -1
    seconds: float = 0.0
    start_node: int = -1

    def to_dict(self) -> dict:
        """Plain dict (visits as dicts)."""
        d = asdict(self)
        return d

    def fault_counts(self) -> dict[str, int]:
        """Fault and handling counters summed over the legs (``{}`` for a drive of no legs)."""
        total: dict[str, int] = {}
        for v in self.visits:
            add_counts(total, v.faults)
        return total


def summarize_visits(visits: Sequence[WaypointVisit]) -> dict:
    """Table I style totals of a path: charge, mean current, obstacle percentage, slope.

    Parameters
    ----------
    visits : sequence of WaypointVisit

    Returns
    -------
    dict
        ``charge_As`` (total), ``mean_current_A`` (charge / time), ``obstacle_pct`` (obstacle
        ticks / ticks * 100), ``slope_deg`` (mean |pitch|+|roll| over all readings, degrees),
        ``seconds`` and ``ticks``.
    """
    ticks = sum(v.ticks for v in visits)
    secs = sum(v.seconds for v in visits)
    charge = sum(v.charge_As for v in visits)
    n_slope = sum(v.slope_readings for v in visits)
    return {
        "charge_As": float(charge),
        "mean_current_A": float(charge / secs) if secs > 0 else float("nan"),
        "obstacle_pct": 100.0 * sum(v.obstacle_ticks for v in visits) / ticks if ticks else float("nan"),
        "slope_deg": math.degrees(sum(v.slope_sum_rad for v in visits) / n_slope) if n_slope else float("nan"),
        "seconds": float(secs),
        "ticks": int(ticks),
    }


class World:
    """A seeded park, robot, sensors and waypoint controller.

    Parameters
    ----------
    config : WorldConfig
    seed : int
        Seeds the one generator used for the layout and all simulation noise.
    name : str
        World name (for state dicts).
    faults : SensorFaults, optional
        Sensor faults to inject (default none).

    Notes
    -----
    Build worlds with :func:`make_world`. After construction the robot stands on a random
    waypoint (as after :meth:`reset`).
    """

    def __init__(self, config: WorldConfig, seed: int = 0, name: str = "park", faults: SensorFaults | None = None):
        if not isinstance(config, WorldConfig):
            raise WorldConfigError(f"config must be a WorldConfig, got {type(config).__name__}")
        self.set_faults(faults)
        self.config = config
        self.name = name
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.frame = GridFrame(config.spacing_m, config.rotation_deg)
        self.layout = build_layout(config, self.frame, self.rng)
        self.graph = WaypointGraph.grid(
            config.rows, config.cols, config.spacing_m, removed=config.removed_cells(),
            origin=tuple(config.origin), rotation_deg=config.rotation_deg,
        )
        if self.graph.n_nodes < 2:
            raise WorldConfigError("bad WorldConfig: root zones leave fewer than two waypoints")
        self._node_xy = np.ascontiguousarray(self.graph.xy, dtype=np.float64)
        self._P = self._params()
        self._surf = np.ascontiguousarray([s[1:] for s in SURFACES], dtype=np.float64)
        self._st = np.zeros(K.N_STATE)
        self._peds = np.zeros((int(config.n_pedestrians), 4))
        self._pxy = np.zeros((int(config.n_pedestrians), 2))
        self._hit = np.zeros(int(self._P[K.N_BEAMS]), np.int8)
        self._obstacles: list[tuple[float, float, float, bool]] = []
        self._closed_edges: set[tuple[int, int]] = set()
        self._closed_nodes: set[int] = set()
        self._scenario_version = 0
        self._truth_cache: dict = {}
        self._calibration: dict[str, Calibration] | None = None
        self._rebuild_scenario()
        self.robot_node = -1
        self.reset()

    # ------------------------------------------------------------------ setup
    def _params(self) -> np.ndarray:
        c = self.config
        P = np.zeros(K.N_PARAMS)
        step = math.radians(c.lidar_step_deg)
        n_beams = int(round(c.lidar_fov_deg / c.lidar_step_deg)) + 1
        fov_min = -math.radians(c.lidar_fov_deg) / 2
        win = math.radians(c.front_window_deg)
        vals = {
            K.DT: c.dt_s, K.SPEED: c.speed_mps, K.W_DRIVE: c.turn_drive_radps, K.W_INPLACE: c.turn_inplace_radps,
            K.KP: c.heading_gain, K.R_ROBOT: c.robot_radius_m, K.TRACK: c.track_m, K.WHEELBASE: c.wheelbase_m,
            K.MG2: c.mass_kg * 9.81 / 2, K.I_IDLE: c.idle_current_A, K.I_SPEED: c.speed_current_A_per_mps,
            K.K_F: c.force_per_A_N, K.REGEN: c.regen_fraction, K.SCRUB: c.scrub_coeff, K.GPS_SIG: c.gps_sigma_m,
            K.GPS_TAU: c.gps_tau_s, K.GPS_WHITE: c.gps_white_m, K.GPS_PERIOD: c.gps_period_ticks,
            K.GPS_ALPHA: c.gps_filter_alpha, K.IMU_HEAD: c.imu_heading_sd_rad, K.IMU_TILT: c.imu_tilt_sd_rad,
            K.LIDAR_H: c.lidar_height_m, K.FOV_MIN: fov_min, K.LIDAR_STEP: step, K.N_BEAMS: n_beams,
            K.LIDAR_NOISE: c.lidar_noise_m, K.HEAD_TOL: c.heading_tol_rad, K.REACH: c.reach_m,
            K.TIMEOUT_TICKS: int(round(c.timeout_s / c.dt_s)), K.OBS_RANGE: c.obstacle_range_m,
            K.MIN_RUN: c.obstacle_min_run, K.WIN_LO: int(math.ceil((-win - fov_min) / step - 1e-9)),
            K.WIN_HI: int(math.floor((win - fov_min) / step + 1e-9)), K.AVOID_TICKS: int(round(c.avoid_drive_s / c.dt_s)),
            K.PED_R: c.pedestrian_radius_m, K.NOISE: 1.0, K.CLOSE_R: 0.5 * c.spacing_m,
            K.GPS_GATE: c.gps_gate_m, K.TILT_LIMIT: c.imu_tilt_limit_rad, K.HEAD_GATE: c.imu_heading_gate_rad,
            K.CUR_LIMIT: c.current_limit_A,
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
        self._fc = np.zeros(N_COUNTERS, np.int64)

    # ------------------------------------------------------------------ properties
    @property
    def position_estimate(self) -> tuple[float, float]:
        """The robot's own (x, y) estimate: GPS fixes blended into odometry."""
        return float(self._st[K.EX]), float(self._st[K.EY])

    @property
    def sim_time_s(self) -> float:
        """Simulated seconds since the last :meth:`reset`."""
        return float(self._st[K.T])

    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """True (x east m, y north m, heading rad CCW from east)."""
        return float(self._st[K.X]), float(self._st[K.Y]), float(self._st[K.PSI])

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
            K._move_pedestrians(tmp, self.layout.road, self.layout.road_cum, 0.0, out)
        return out

    def height(self, x, y) -> np.ndarray:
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
        h = K.heights_at(self.layout.heights, self.layout.tg, xy)
        return float(h[0]) if np.ndim(x) == 0 else h.reshape(np.shape(x))

    def surface(self, x: float, y: float) -> str:
        """Name of the surface at an east/north position (grass, paved, dirt, roots)."""
        return SURFACES[int(K.surface_at(self.layout.surface, self.layout.tg, float(x), float(y)))][0]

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
        st = self._st
        st[:] = 0.0
        st[K.X], st[K.Y] = self._node_xy[node]
        st[K.PSI] = self.rng.uniform(-math.pi, math.pi)
        st[K.GEX], st[K.GEY] = self.rng.normal(0.0, self.config.gps_sigma_m, 2)
        st[K.EX], st[K.EY] = st[K.X] + st[K.GEX], st[K.Y] + st[K.GEY]
        st[K.MODE] = K.ROTATE
        K.init_memory(st)
        if len(self._peds):
            lo, hi = self.config.pedestrian_speed_mps
            K.init_pedestrians(self._peds, self.layout.road_cum, float(lo), float(hi), self._ped_lateral(), self.rng)
        self.robot_node = node
        return node

    def _check_node(self, node) -> int:
        try:
            node = int(node)
        except (TypeError, ValueError):
            raise WorldError(f"a waypoint is a node id, got {node!r}") from None
        if not 0 <= node < self.graph.n_nodes:
            raise WorldError(f"no waypoint {node} (the graph has {self.graph.n_nodes})")
        return node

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
        nodes = [self._check_node(v) for v in nodes]
        if not nodes or nodes[0] != self.robot_node:
            raise WorldError(f"a drive starts where the robot is (node {self.robot_node}), got {nodes[:1]}")
        for a, b in zip(nodes[:-1], nodes[1:]):
            lo, hi = self.graph.indptr[a], self.graph.indptr[a + 1]
            if b not in self.graph.indices[lo:hi]:
                raise WorldError(f"no edge {self.graph.cell(a)} -> {self.graph.cell(b)} in the world graph")
        res = DriveResult(start_node=nodes[0], end_node=nodes[0])
        t0 = self.sim_time_s
        out = np.zeros(K.N_OUT)
        dt = self.config.dt_s
        for a, b in zip(nodes[:-1], nodes[1:]):
            tx, ty = self._node_xy[b]
            leg_len = float(np.hypot(*(self._node_xy[b] - self._node_xy[a])))
            self._st[K.AVOID] = 0.0
            self._st[K.WASBLK] = 0.0
            K.run_leg(self._st, self._P, float(tx), float(ty), (a, b) in self._closed_edges, leg_len,
                      self.layout.heights, self.layout.tg, self.layout.surface, self._surf, self._circ, self._coll,
                      self._peds, self.layout.road, self.layout.road_cum, self._closed_xy, self.rng, out, self._hit,
                      self._pxy, self._F, self._fc)
            visit = _visit(b, a, out, dt)
            visit.faults = counts_dict(self._fc)
            res.visits.append(visit)
            if out[K.O_REACHED] < 0.5:
                res.timed_out, res.timeout_node = True, b
                self._teleport(a)
                break
            self.robot_node = b
        res.end_node = self.robot_node
        res.seconds = self.sim_time_s - t0
        return res

    def _teleport(self, node: int, add_time: bool = True) -> None:
        st = self._st
        if add_time:
            st[K.T] += math.hypot(st[K.X] - self._node_xy[node, 0], st[K.Y] - self._node_xy[node, 1]) / self.config.speed_mps
        st[K.X], st[K.Y] = self._node_xy[node]
        st[K.EX], st[K.EY] = st[K.X] + st[K.GEX], st[K.Y] + st[K.GEY]
        st[K.MODE], st[K.VPREV], st[K.AVOID], st[K.WASBLK] = K.ROTATE, 0.0, 0.0, 0.0
        K.init_memory(st)
        self.robot_node = node

    # ------------------------------------------------------------------ calibration and truth
    def calibrate(self, n_drives: int = 40, rng: np.random.Generator | None = None,
                  steps: tuple[int, int] = (3, 5)) -> dict[str, Calibration]:
        """Drive random short routes and fit the sensor -> cost calibrations (mean +/- 2 sd).

        Parameters
        ----------
        n_drives : int
            Number of random routes. Before each, the robot is carried (no time, no
            measures) to a random waypoint, so the readings cover the whole park.
        rng : numpy.random.Generator, optional
            Chooses the routes (default: the world's generator). Sensor noise always comes
            from the world's generator.
        steps : (int, int)
            Inclusive range of the number of waypoints per route.

        Returns
        -------
        dict
            ``{"current", "obstacle", "slope"}`` -> :class:`~spikenav.layers.Calibration`.

        Notes
        -----
        Current and slope use the paper's band, mean +/- 2 sd of the per-waypoint readings.
        The obstacle fraction is mostly 0, where mean - 2 sd would be negative and map "no
        obstacle" to a mid cost; its band is [0, mean + 2 sd] instead (upper end at least 0.05
        so the sd is never 0), i.e. no obstacle in view is always the minimum cost.

        The drives are real drives: they advance :attr:`sim_time_s`, draw from the world's
        generator and leave the robot where the last route ended (read :attr:`robot_node`,
        or call :meth:`reset`, afterwards). The result is kept as the default for :meth:`truth`.
        """
        if int(n_drives) < 1:
            raise WorldError(f"calibration needs at least one drive, got {n_drives}")
        route_rng = self.rng if rng is None else rng
        lo, hi = int(steps[0]), int(steps[1])
        if not 1 <= lo <= hi:
            raise WorldError(f"steps must be 1 <= lo <= hi, got {steps!r}")
        cur, obs, slo = [], [], []
        for _ in range(int(n_drives)):
            # Start each route on a random waypoint so the band covers the whole park.
            self._teleport(int(route_rng.integers(self.graph.n_nodes)), add_time=False)
            route = [self.robot_node]
            for _ in range(int(route_rng.integers(lo, hi + 1))):
                nb = self.graph.neighbours(route[-1])
                if len(route) > 1:
                    nb = nb[nb != route[-2]] if len(nb) > 1 else nb
                route.append(int(nb[route_rng.integers(len(nb))]))
            for v in self.drive(route).visits:
                if v.ticks:
                    cur.append(v.current_mean_A)
                    obs.append(v.obstacle_fraction)
                    slo.append(v.slope_mean_rad)
        if len(cur) < 2:
            raise WorldError("calibration collected fewer than two readings; use more drives")
        o = np.asarray(obs)
        high = max(float(o.mean() + 2.0 * o.std(ddof=1)), 0.05)
        cal = {
            "current": Calibration.fit(cur),
            "obstacle": Calibration(mean=high / 2.0, sd=high / 4.0),
            "slope": Calibration.fit(slo),
        }
        self._calibration = cal
        return cal

    def truth_raw(self) -> dict[str, np.ndarray]:
        """Per-edge expected raw measures by the world's own model (cached per scenario).

        Every directed edge is driven ``truth_repeats`` times from its source waypoint, heading
        already aligned (the turn at the start depends on the path, not on the edge), with
        fresh GPS errors and pedestrians, from a generator derived from the world's seed, so
        the world's own generator is untouched and the truth is the same for every run.

        Returns
        -------
        dict
            ``current`` (A), ``obstacle`` (fraction), ``slope`` (rad), ``timeout`` (rate), each
            of shape ``(n_edges,)``.
        """
        key = self._scenario_version
        if key not in self._truth_cache:
            g = self.graph
            src, dst = g.edge_src, g.edge_dst
            closed = np.array([(int(a), int(b)) in self._closed_edges for a, b in zip(src, dst)], dtype=np.bool_)
            reps = int(self.config.truth_repeats)
            result = np.zeros((g.n_edges, reps, 4))
            lo, hi = self.config.pedestrian_speed_mps
            trng = np.random.default_rng([self.seed, 0x7275])
            K.truth_kernel(np.ascontiguousarray(self._node_xy[src]), np.ascontiguousarray(self._node_xy[dst]), closed,
                           np.ascontiguousarray(g.edge_length_m, dtype=np.float64), reps, self._P,
                           self.layout.heights, self.layout.tg, self.layout.surface, self._surf, self._circ,
                           self._coll, self.layout.road, self.layout.road_cum, self._closed_xy,
                           int(self.config.n_pedestrians), float(lo), float(hi), self._ped_lateral(), trng, result)
            m = result.mean(axis=1)
            raw = {"current": m[:, 0], "obstacle": m[:, 1], "slope": m[:, 2], "timeout": m[:, 3]}
            for v in raw.values():
                v.setflags(write=False)
            self._truth_cache = {key: raw}
        return self._truth_cache[key]

    def truth(self, calibration: dict[str, Calibration] | None = None) -> dict[str, np.ndarray]:
        """Per-edge expected cost per layer in [1, 10], for scoring learned maps.

        Parameters
        ----------
        calibration : dict, optional
            As returned by :meth:`calibrate` (default: the last calibration of this world).

        Returns
        -------
        dict
            ``current``, ``obstacle``, ``slope``: the calibrated expected measures;
            ``blocked``: ``1 + 9 * timeout rate`` (10 for an edge that always times out).
        """
        if calibration is None:
            calibration = self._calibration
        if calibration is None:
            raise WorldError("truth needs a calibration: call world.calibrate() first or pass one")
        raw = self.truth_raw()
        out = {name: np.asarray(calibration[name].to_cost(raw[name]), dtype=np.float64)
               for name in ("current", "obstacle", "slope")}
        out["blocked"] = COST_MIN + (COST_MAX - COST_MIN) * raw["timeout"]
        return out

    # ------------------------------------------------------------------ scenario changes
    def place_obstacle(self, at=None, *, cell=None, radius_m: float = 0.4, lidar_visible: bool = True) -> int:
        """Put an obstacle into the park (the paper's adaptation experiment).

        Parameters
        ----------
        at : int or (x, y), optional
            A waypoint id, or east/north metres.
        cell : (row, col), optional
            Grid coordinates instead (floats allowed, e.g. between two waypoints).
        radius_m : float
            Radius of the (cylindrical) obstacle.
        lidar_visible : bool
            False makes it bench-like: it blocks the robot but the LiDAR does not see it.

        Returns
        -------
        int
            Index of the placed obstacle.
        """
        if (at is None) == (cell is None):
            raise WorldError("give exactly one of a waypoint / position or cell=(row, col)")
        if not radius_m > 0:
            raise WorldError(f"obstacle radius must be positive, got {radius_m}")
        if cell is not None:
            xy = self.frame.to_xy(np.asarray(cell, dtype=np.float64))
        elif np.ndim(at) == 0:
            xy = self._node_xy[self._check_node(at)]
        else:
            xy = np.asarray(at, dtype=np.float64).reshape(2)
        self._obstacles.append((float(xy[0]), float(xy[1]), float(radius_m), bool(lidar_visible)))
        self._rebuild_scenario()
        return len(self._obstacles) - 1

    def close_edge(self, i: int, j: int, both: bool = True) -> None:
        """Make the leg ``i -> j`` impassable (a barrier halfway); ``both`` closes ``j -> i`` too."""
        i, j = self._check_node(i), self._check_node(j)
        self._closed_edges.add((i, j))
        if both:
            self._closed_edges.add((j, i))
        self._rebuild_scenario()

    def close_waypoint(self, node: int) -> None:
        """Make a waypoint unreachable: the robot cannot get within half a grid spacing of it."""
        self._closed_nodes.add(self._check_node(node))
        self._rebuild_scenario()

    def clear_scenario(self) -> None:
        """Remove every placed obstacle and closure."""
        self._obstacles.clear()
        self._closed_edges.clear()
        self._closed_nodes.clear()
        self._rebuild_scenario()

    # ------------------------------------------------------------------ checkpointing
    def state_dict(self) -> dict:
        """JSON-serialisable state: rng, robot, pedestrians, clock and scenario changes."""
        return {
            "version": _STATE_VERSION,
            "world": self.name,
            "seed": self.seed,
            "config": self.config.to_dict(),
            "rng": self.rng.bit_generator.state,
            "robot": [float(v) for v in self._st],
            "robot_node": int(self.robot_node),
            "pedestrians": self._peds.tolist(),
            "scenario": {
                "obstacles": [list(o) for o in self._obstacles],
                "closed_edges": sorted([list(e) for e in self._closed_edges]),
                "closed_nodes": sorted(self._closed_nodes),
            },
            "calibration": None if self._calibration is None
            else {k: v.to_dict() for k, v in self._calibration.items()},
            "faults": self.faults.to_dict(),
        }

    def load_state_dict(self, d: dict) -> None:
        """Restore :meth:`state_dict` output into a world built with the same name, seed and config."""
        try:
            version = d["version"]
            if version not in (1, _STATE_VERSION):
                raise WorldError(f"unsupported world state version {version!r}")
            # Fields added to WorldConfig after a state was saved count as their defaults.
            saved_config = {**WorldConfig().to_dict(), **d["config"]} if version == 1 else d["config"]
            if d["world"] != self.name or int(d["seed"]) != self.seed or saved_config != self.config.to_dict():
                raise WorldError("world state is from a different world (name, seed or config differ)")
            if SensorFaults.from_dict(d.get("faults")) != self.faults:
                raise WorldError("world state was saved with other sensor faults")
            rng = np.random.default_rng()
            rng.bit_generator.state = d["rng"]
            st = np.asarray(d["robot"], dtype=np.float64)
            peds = np.asarray(d["pedestrians"], dtype=np.float64).reshape(-1, 4)
            n_state = K.N_STATE_V1 if version == 1 else K.N_STATE
            if st.shape != (n_state,) or peds.shape != self._peds.shape:
                raise WorldError("world state has the wrong robot or pedestrian shape")
            if version == 1:
                st = np.concatenate([st, np.zeros(K.N_STATE - K.N_STATE_V1)])
                K.init_memory(st)
            sc = d["scenario"]
            obstacles = [(float(x), float(y), float(r), bool(v)) for x, y, r, v in sc["obstacles"]]
            closed_edges = {(int(a), int(b)) for a, b in sc["closed_edges"]}
            closed_nodes = {int(v) for v in sc["closed_nodes"]}
            node = self._check_node(d["robot_node"])
            cal = d.get("calibration")
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, WorldError):
                raise
            raise WorldError(f"malformed world state: {exc}") from None
        self.rng = rng
        self._st[:] = st
        self._peds[:] = peds
        self.robot_node = node
        self._obstacles, self._closed_edges, self._closed_nodes = obstacles, closed_edges, closed_nodes
        self._calibration = None if cal is None else {k: Calibration(**v) for k, v in cal.items()}
        self._rebuild_scenario()


def _visit(node: int, from_node: int, out: np.ndarray, dt: float) -> WaypointVisit:
    ticks = int(out[K.O_TICKS])
    n = max(ticks, 1)
    nan = float("nan")
    return WaypointVisit(
        node=int(node), from_node=int(from_node), seconds=ticks * dt, ticks=ticks,
        current_mean_A=float(out[K.O_CUR] / n) if ticks else nan, charge_As=float(out[K.O_CUR] * dt),
        obstacle_ticks=int(out[K.O_OBS]), obstacle_fraction=float(out[K.O_OBS] / n) if ticks else nan,
        slope_mean_rad=float(out[K.O_SLOPE] / n) if ticks else nan, slope_sum_rad=float(out[K.O_SLOPE]),
        slope_readings=int(out[K.O_SLOPE_N]), reached=bool(out[K.O_REACHED] > 0.5),
    )


#: Registered world names -> default config factories.
WORLDS = {"park": WorldConfig}
#: Worlds built by their own function, ``"module:function"`` called as ``f(seed=, faults=, **overrides)``.
WORLD_BUILDERS = {"aldrich": "spikenav.world.aldrich_world:make_aldrich"}


def make_world(name: str = "park", seed: int = 0, faults: SensorFaults | None = None, **overrides) -> World:
    """Build a named world.

    Parameters
    ----------
    name : str
        ``"park"`` (the authors' Aldrich Park-like grid).
    seed : int
        Seed of the world's single generator.
    faults : SensorFaults, optional
        Sensor faults to inject (default none).
    **overrides
        :class:`WorldConfig` fields to change (e.g. ``n_pedestrians=0``, ``rows=9``).

    Returns
    -------
    World

    Raises
    ------
    WorldConfigError
        Unknown world, unknown field or a bad value.
    """
    if name not in WORLDS and name not in WORLD_BUILDERS:
        raise WorldConfigError(f"unknown world {name!r}; known: {', '.join(sorted({*WORLDS, *WORLD_BUILDERS}))}")
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise WorldConfigError(f"seed must be an integer, got {seed!r}") from None
    if name in WORLD_BUILDERS:
        import importlib

        module, func = WORLD_BUILDERS[name].split(":")
        return getattr(importlib.import_module(module), func)(seed=seed, faults=faults, **overrides)
    return World(WORLDS[name].from_overrides(**overrides), seed=seed, name=name, faults=faults)
