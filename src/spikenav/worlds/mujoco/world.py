"""``--world mujoco``: the park's layout, the Jackal on MuJoCo, the shared robot driving it.

The layout (terrain, surfaces, trees, benches, people on the road, root zones) is the park
world's, from the same seed; the terrain becomes a MuJoCo heightfield, trees tall cylinders,
benches low boxes under the scan plane. The robot is :mod:`spikenav.robot`'s, the same
controller and measurement pipeline as in every world: this module is only the adapter
(:class:`_Ticks`, a :class:`~spikenav.robot.drive.TickWorld`) that turns the sensor messages of
:mod:`.sensors` into the robot's readings and the robot's (v, w) into wheel commands. Each
10 Hz tick: people move, the sensors publish, the robot reads and commands, the wheels follow
for 20 physics steps of 5 ms. Current draw, slope readings and blocking all come out of the
physics.

Timeout recovery is the park world's: the robot is carried back to the previous waypoint and
the drive-back time is added to the clock.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from spikenav.robot import state as robot_state
from spikenav.robot.drive import Readings, Robot, drive_path
from spikenav.robot.legs import DriveResult
from spikenav.robot.params import RobotConfig
from spikenav.worlds.aldrich.world import TwinWorld, twin_layout
from spikenav.worlds.mujoco.physics import Physics
from spikenav.worlds.mujoco.sensors import DriveFeedback, Imu, LaserScan, NavSatFix, quat_to_rpy
from spikenav.worlds.mujoco.statics import hfield_shape_for
from spikenav.worlds.mujoco.truth_cache import load_truth, save_truth, truth_key
from spikenav.worlds.mujoco.vehicle import SURFACE_FRICTION
from spikenav.worlds.park import indices as park_indices
from spikenav.worlds.park.config import WorldConfig, WorldConfigError, WorldError
from spikenav.worlds.park.faults import SensorFaults
from spikenav.worlds.park.terrain import GridFrame, build_layout
from spikenav.worlds.park.world import World

_STATE_VERSION = 2
#: The twin's one sliding friction (grass-like); its rolling resistance is per cell.
TWIN_FRICTION = 0.75
ROOTS_ID = 3


class _Ticks:
    """The physics as the shared robot sees it: messages -> :class:`Readings`, (v, w) -> wheels.

    This is the one place where sensor messages become robot units: the IMU's REP 103 pitch
    (nose down) becomes the robot's nose-up pitch, a scan's no-returns stay ``inf`` (no hit),
    the drive feedback gives the per-side currents and the wheel odometry (m/s).
    """

    def __init__(self, phys: Physics, dt: float, clock=None):
        self.phys, self.dt, self.clock = phys, float(dt), clock

    def sense(self) -> Readings:
        r = Readings()
        for msg in self.phys.sense(self.dt):
            if isinstance(msg, Imu):
                roll, pitch, yaw = quat_to_rpy(msg.orientation)
                r.imu = (roll, -pitch, yaw)
            elif isinstance(msg, LaserScan):
                r.ranges = msg.ranges
            elif isinstance(msg, NavSatFix):
                r.fix = (msg.east_m, msg.north_m)
            elif isinstance(msg, DriveFeedback):
                self._fb = msg
        return r

    def act(self, v: float, w: float) -> tuple[float, float, float]:
        self.phys.act(v, w, self.dt)
        if self.clock is not None:
            self.clock(self.dt)
        fb = self.phys.sensors.drive_feedback(self.phys.tau_motoring, self.phys.tau_braking, self.phys.d.qvel)
        wheel = 0.5 * (fb.measured_velocity[0] + fb.measured_velocity[1]) * self.phys.jackal.wheel_radius_m
        return fb.current_A[0], fb.current_A[1], wheel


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

    def __init__(
        self,
        config: WorldConfig,
        seed: int = 0,
        name: str = "mujoco",
        faults: SensorFaults | None = None,
        lidar: bool = True,
    ):
        _refuse_faults(faults)
        if not isinstance(config, WorldConfig):
            raise WorldConfigError(f"config must be a WorldConfig, got {type(config).__name__}")
        hfield_shape_for(config)  # refuses a heightfield too large before anything is allocated
        rng = np.random.default_rng(int(seed))
        frame = GridFrame(config.spacing_m, config.rotation_deg)
        layout = build_layout(config, frame, rng)
        self._setup(config, seed, name, rng, frame, layout, config.waypoint_graph(), lidar)

    def _setup(self, config, seed, name, rng, frame, layout, graph, lidar) -> None:
        """What :class:`~spikenav.worlds.World`'s calibration, scenario and checkpoint methods use."""
        if graph.n_nodes < 2:
            raise WorldConfigError("bad WorldConfig: root zones leave fewer than two waypoints")
        self.set_faults(None)
        self.config, self.name, self.seed, self.rng = config, name, int(seed), rng
        self.frame, self.layout, self.graph = frame, layout, graph
        self._node_xy = np.ascontiguousarray(graph.xy, dtype=np.float64)
        self.robot_config = RobotConfig.from_world_config(config)
        self._W = np.zeros(
            park_indices.N_WSTATE
        )  # the park's kernel state: unused here, kept for the checkpoint layout
        self._R = robot_state.new_state()
        self._peds = np.zeros((int(config.n_pedestrians), 4))
        self._obstacles: list[tuple[float, float, float, bool]] = []
        self._closed_edges: set[tuple[int, int]] = set()
        self._closed_nodes: set[int] = set()
        self._scenario_version = 0
        self._truth_cache: dict = {}
        self._calibration = None
        self.recorder = None
        self._lidar_on = bool(lidar)
        self._phys: Physics | None = None
        self._robot: Robot | None = None
        self._clock = 0.0
        self._rebuild_scenario()
        self.robot_node = -1
        self.reset()

    # ------------------------------------------------------------------ scenario -> physics
    def _rebuild_scenario(self) -> None:
        super()._rebuild_scenario()
        old = self._phys
        self._phys = self._physics(self.rng)
        if old is not None:
            self._phys.copy_robot_from(old)
        if self._robot is None:
            self._robot = Robot(self.robot_config)

    def _friction_table(self):
        """(sliding friction, rolling resistance) per surface id; None: the park's surfaces."""
        return None

    def _physics(self, rng) -> Physics:
        return Physics(
            self.config,
            self.frame,
            self.layout,
            rng,
            obstacles=self._obstacles,
            closed_edges=self._closed_edges,
            closed_nodes=self._closed_nodes,
            node_xy=self._node_xy,
            lidar=self._lidar_on,
            friction=self._friction_table(),
        )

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
        if self._phys is None:  # only inside __init__, before the first scenario build
            raise WorldError("the mujoco world's physics is not built yet")
        return self._phys

    @property
    def robot(self) -> Robot:
        """The shared robot (:class:`spikenav.robot.drive.Robot`) driving here."""
        if self._robot is None:  # only inside __init__, before the first scenario build
            raise WorldError("the mujoco world's robot is not built yet")
        return self._robot

    @property
    def position_estimate(self) -> tuple[float, float]:
        """The robot's own estimate of its ``(x, y)`` in metres."""
        x, y, _ = self.robot.estimate
        return x, y

    @property
    def sim_time_s(self) -> float:
        """Simulated seconds since the last reset."""
        return float(self._clock)

    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """The true ``(x, y, heading)`` of the robot in the physics."""
        return self.physics.pose()

    def pedestrian_xy(self) -> np.ndarray:
        """Return the pedestrians' ``(x, y)`` positions, one row each."""
        return self.physics.people_xy()

    def _tick(self, dt: float) -> None:
        self._clock += dt

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, node: int | None = None) -> int:
        """Start an episode: reseed if ``seed`` is given, place the robot at ``node`` (random if None) and return it."""
        if seed is not None:
            self.rng = np.random.default_rng(int(seed))
        self.physics.sensors.rng = self.rng
        if node is None:
            node = int(self.rng.integers(self.graph.n_nodes))
        node = self._check_node(node)
        psi = self.rng.uniform(-math.pi, math.pi)
        self.physics.place_robot(self._node_xy[node], psi)
        self.physics.sensors.reset_gps()
        self.physics.init_people(self.rng)
        self._put_down(self.physics, self.robot)
        self._clock = 0.0
        self.robot_node = node
        return node

    @staticmethod
    def _put_down(phys: Physics, robot: Robot) -> None:
        """Tell the robot where it was put, as a pose message would: the estimate with the GPS error."""
        x, y, psi = phys.pose()
        robot.place(x + phys.sensors.gps_err[0], y + phys.sensors.gps_err[1], psi)

    def drive(self, nodes: Sequence[int]) -> DriveResult:
        """Drive the waypoints ``nodes`` in the physics; on a timeout put the robot at the last waypoint reached.

        Returns
        -------
        DriveResult
            The visits, with ``end_node`` the robot's node afterwards and ``seconds`` the simulated time taken.
        """
        nodes = self._check_path(nodes)
        t0 = self._clock
        res = drive_path(_Ticks(self.physics, self.config.dt_s, self._tick), self.robot, nodes, self._node_xy)
        if res.timed_out:
            self._teleport(nodes[len(res.visits) - 1])
        else:
            self.robot_node = res.end_node
        res.end_node = self.robot_node
        res.seconds = self._clock - t0
        return res

    def _teleport(self, node: int, add_time: bool = True) -> None:
        x, y, psi = self.physics.pose()
        if add_time:
            self._clock += math.hypot(x - self._node_xy[node, 0], y - self._node_xy[node, 1]) / self.config.speed_mps
        self.physics.place_robot(self._node_xy[node], psi)
        self._put_down(self.physics, self.robot)
        self.robot_node = node

    # ------------------------------------------------------------------ truth
    def truth_raw(self) -> dict[str, np.ndarray]:
        """Per-edge expected raw measures, each edge driven on MuJoCo from its aligned source.

        Like the park world's: ``truth_repeats`` drives per directed edge, fresh GPS errors and
        people, on a separate physics instance and robot with a generator derived from the
        seed, so the world's own state and stream are untouched. Computed once per world and
        kept on disk (:mod:`.truth_cache`): the same seed, configuration and scenario load it.
        """
        key = self._scenario_version
        if key not in self._truth_cache:
            disk_key = truth_key(self)
            raw = load_truth(disk_key, self.graph.n_edges)
            if raw is None:
                raw = self.compute_truth_raw()
                save_truth(disk_key, raw)
            for arr in raw.values():
                arr.setflags(write=False)
            self._truth_cache = {key: raw}
        return self._truth_cache[key]

    def compute_truth_raw(self) -> dict[str, np.ndarray]:
        """:meth:`truth_raw` computed on the physics, without the disk cache."""
        g = self.graph
        reps = int(self.config.truth_repeats)
        trng = np.random.default_rng([self.seed, 0x7275])
        phys = self._physics(trng)
        robot = Robot(self.robot_config)
        ticks = _Ticks(phys, self.config.dt_s)
        result = np.zeros((g.n_edges, reps, 4))
        from spikenav._util.progress import progress_bar  # minutes of physics: show them (a TTY only)

        with progress_bar(f"MuJoCo truth ({reps} drive(s) per edge)", g.n_edges) as update:
            for e, (a, b) in enumerate(zip(g.edge_src, g.edge_dst)):
                pa, pb = self._node_xy[a], self._node_xy[b]
                for k in range(reps):
                    phys.place_robot(pa, math.atan2(pb[1] - pa[1], pb[0] - pa[0]))
                    phys.sensors.reset_gps()
                    phys.init_people(trng)
                    self._put_down(phys, robot)
                    v = drive_path(ticks, robot, [int(a), int(b)], self._node_xy).visits[0]
                    result[e, k] = (v.current_mean_A, v.obstacle_fraction, v.slope_mean_rad, 0.0 if v.reached else 1.0)
                update()
        m = result.mean(axis=1)
        return {"current": m[:, 0], "obstacle": m[:, 1], "slope": m[:, 2], "timeout": m[:, 3]}

    # ------------------------------------------------------------------ checkpointing
    def state_dict(self) -> dict:
        """Return the world's checkpoint: the base state plus the MuJoCo clock, physics and robot filter state."""
        d = super().state_dict()
        r = self.robot
        d["mujoco"] = {
            "version": _STATE_VERSION,
            "clock": self._clock,
            "physics": self.physics.state(),
            "robot": {"R": r.R.tolist(), "L": r.L.tolist(), "hc": r.hc.tolist()},
        }
        return d

    def load_state_dict(self, d: dict) -> None:
        """Restore a checkpoint made by :meth:`state_dict`.

        Raises
        ------
        WorldError
            If the state has no or a malformed ``mujoco`` section, or another version.
        """
        try:
            mj = d["mujoco"]
            if mj["version"] != _STATE_VERSION:
                raise WorldError(f"unsupported mujoco world state version {mj['version']!r}")
        except (KeyError, TypeError):
            raise WorldError("malformed world state: no mujoco section") from None
        super().load_state_dict(d)  # rng, scenario (rebuilds the physics), calibration
        self.physics.sensors.rng = self.rng
        try:
            self.physics.load_state(mj["physics"])
            r = self.robot
            for name in ("R", "L", "hc"):
                arr = getattr(r, name)
                val = np.asarray(mj["robot"][name], dtype=arr.dtype)
                if val.shape != arr.shape:
                    raise ValueError(f"robot {name} has the wrong shape")
                arr[:] = val
            self._clock = float(mj["clock"])
        except (KeyError, TypeError, ValueError) as exc:
            raise WorldError(f"malformed mujoco world state: {exc}") from None


class MujocoAldrichWorld(TwinWorld, MujocoWorld):
    """The Aldrich Park twin (:class:`~spikenav.worlds.aldrich.twin.TwinSpec`) on MuJoCo.

    The twin's terrain becomes the heightfield, its trees and benches geoms, its walkway the
    people's; every waypoint cell has the twin's fitted rolling resistance (one sliding
    friction everywhere, as the paper found similar current on every surface). Calibration
    drives as the park does and then uses the twin's band, as ``--world aldrich`` does.
    """

    def __init__(self, spec, config: WorldConfig, seed: int = 0, name: str = "mujoco-aldrich", lidar: bool = True):
        self.spec = spec
        self._setup(
            config,
            seed,
            name,
            np.random.default_rng(int(seed)),
            spec.frame,
            twin_layout(spec, config),
            spec.graph,
            lidar,
        )

    def _friction_table(self):
        crr = np.asarray(self.spec.cell_crr, float)
        mu = np.full(len(crr), TWIN_FRICTION)
        mu[-1] = SURFACE_FRICTION[ROOTS_ID][0]
        return np.column_stack([mu, crr])


def _refuse_faults(faults) -> None:
    if faults is not None and faults != SensorFaults():
        raise WorldConfigError("the mujoco world injects no sensor faults; run without --faults")
