"""World configuration: the park layout and the robot, in one frozen dataclass.

Layout features are given in *grid coordinates* ``(row, col)`` as floats (row 0 north, col 0
west, one unit = ``spacing_m``), so they stay on the same waypoints whatever the grid rotation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from spikenav.core.errors import SpikenavError
from spikenav.core.graph import WaypointGraph


class WorldError(SpikenavError, ValueError):
    """A world call cannot be carried out (unknown world, bad path, unknown waypoint, bad state)."""


class WorldConfigError(WorldError):
    """A :class:`WorldConfig` value is out of range or unknown."""


#: Surface id -> (name, rolling resistance coefficient, vibration sd [rad],
#: motor-current noise sd [A], speed factor). Thick grass is the default surface.
#: Rolling resistance: the paper "found similar values [of current] between the grass, dirt
#: road, and pavement", so the three differ little here (flat legs: grass 1.05 A, pavement
#: 1.03 A; an uphill leg 2.84 A): slope and turning dominate the current (docs/modelling.md).
SURFACES = (
    ("grass", 0.045, 0.020, 0.10, 0.97),
    ("paved", 0.035, 0.004, 0.04, 1.00),
    ("dirt", 0.040, 0.012, 0.07, 0.99),
    # Root structures: the wheels spin and the robot barely moves (intraversable).
    ("roots", 0.30, 0.060, 0.20, 0.05),
)
GRASS, PAVED, DIRT, ROOTS = 0, 1, 2, 3

#: Root-structure zones removed from the park graph, as inclusive (row0, row1, col0, col1)
#: rectangles: 12 + 12 + 9 + 6 + 6 + 1 = 46 cells, as many as the authors removed of 289.
DEFAULT_ROOT_ZONES = (
    (0, 2, 13, 16),
    (14, 16, 0, 3),
    (10, 12, 3, 5),
    (4, 5, 14, 16),
    (15, 16, 8, 10),
    (16, 16, 11, 11),
)


@dataclass(frozen=True)
class WorldConfig:
    """Everything that defines a simulated world (defaults: the ``park`` world).

    Attributes are grouped as grid, terrain, obstacles, robot, sensors and controller. Lengths
    are metres, angles radians unless named ``_deg``, times seconds, currents amperes.

    Raises
    ------
    WorldConfigError
        A value out of range (:meth:`from_overrides`: also an unknown field).

    Examples
    --------
    >>> from spikenav.worlds import WorldConfig
    >>> config = WorldConfig.from_overrides(rows=5, cols=5, root_zones=(), n_pedestrians=0)
    >>> config.rows, config.spacing_m
    (5, 5.0)
    >>> config.to_dict()["rows"]
    5
    """

    # -- grid
    rows: int = 17
    cols: int = 17
    spacing_m: float = 5.0
    origin: tuple[float, float] = (33.646362, -117.843127)
    rotation_deg: float = 20.0
    root_zones: tuple = DEFAULT_ROOT_ZONES
    # -- terrain: a hill with a flat ridge along a segment (grid coords), plus gentle rolls
    hill_ridge: tuple = ((13.0, 10.5), (13.0, 17.5))
    hill_height_m: float = 2.5
    hill_top_halfwidth_m: float = 3.0
    hill_side_m: float = 8.0
    undulation_m: float = 0.12
    terrain_res_m: float = 0.5
    road: tuple = ((8.0, -1.0), (8.0, 9.0), (6.0, 13.0), (6.0, 17.0))
    road_width_m: float = 3.0
    dirt_path: tuple = ((-1.0, 2.0), (5.0, 3.0), (12.0, 6.0), (17.0, 7.0))
    dirt_width_m: float = 1.5
    # -- obstacles
    tree_rows: tuple = (((3.5, 6.0), (3.5, 12.0)), ((4.0, 1.5), (11.0, 1.5)))
    tree_spacing_m: float = 3.5
    tree_radius_m: float = 0.25
    tree_jitter_m: float = 0.3
    n_extra_trees: int = 4
    #: Benches as (row, col, angle_deg): block the robot, invisible to the LiDAR.
    benches: tuple = ((8.5, 3.0, 0.0), (5.5, 9.5, 0.0), (13.5, 7.5, 90.0))
    bench_length_m: float = 1.6
    bench_depth_m: float = 0.5
    n_pedestrians: int = 4
    pedestrian_speed_mps: tuple = (1.0, 1.5)
    pedestrian_radius_m: float = 0.25
    # -- robot (Clearpath Jackal-like). Written out, not shared with RobotConfig's (or
    # SensorFaults') field lists, which look alike: these are the world's settings, and
    # RobotConfig.from_world_config derives the robot's from them.
    dt_s: float = 0.1
    speed_mps: float = 0.5
    turn_drive_radps: float = 0.75
    turn_inplace_radps: float = 0.5
    heading_gain: float = 3.0
    robot_radius_m: float = 0.25
    track_m: float = 0.37
    wheelbase_m: float = 0.42
    mass_kg: float = 17.0
    idle_current_A: float = 0.4
    speed_current_A_per_mps: float = 0.8
    force_per_A_N: float = 12.0
    regen_fraction: float = 0.3
    scrub_coeff: float = 0.12
    # -- sensors
    # GPS: "1.2 m precision" read as 2 sd per axis; the error wanders slowly (Gauss-Markov,
    # correlation time gps_tau_s) like a real single-antenna fix, plus a little white noise.
    # Fixes arrive every gps_period_ticks and are blended into dead reckoning (alpha).
    gps_sigma_m: float = 0.6
    gps_tau_s: float = 30.0
    gps_white_m: float = 0.1
    gps_period_ticks: int = 2
    gps_filter_alpha: float = 0.2
    imu_heading_sd_rad: float = 0.01
    imu_tilt_sd_rad: float = 0.003
    lidar_height_m: float = 0.38
    lidar_fov_deg: float = 270.0
    lidar_step_deg: float = 0.5
    lidar_noise_m: float = 0.02
    # -- bad-reading guards (see spikenav.worlds.park.faults): a GPS fix farther than gps_gate_m plus
    # what the robot could have driven from the last good fix is rejected; a tilt beyond
    # imu_tilt_limit_rad (no terrain here is that steep), a heading off the gyro prediction by
    # more than imu_heading_gate_rad, or a current outside [0, current_limit_A] is held.
    gps_gate_m: float = 2.0
    imu_tilt_limit_rad: float = 0.7
    imu_heading_gate_rad: float = 0.3
    current_limit_A: float = 12.0
    # -- controller (paper, "Environment Mapping"): rotate in place until the bearing error is
    # under heading_tol_rad, then drive with a proportional turn capped at turn_drive_radps;
    # a LiDAR run of obstacle_min_run returns under obstacle_range_m inside +/- front_window_deg
    # means blocked: turn away in place until clear, then drive straight for avoid_drive_s.
    heading_tol_rad: float = math.pi / 12
    reach_m: float = 0.9
    timeout_s: float = 45.0
    obstacle_range_m: float = 2.0
    obstacle_min_run: int = 5
    front_window_deg: float = 30.0
    avoid_drive_s: float = 2.0
    # -- truth
    truth_repeats: int = 2

    def __post_init__(self) -> None:
        def need(ok: bool, msg: str) -> None:
            if not ok:
                raise WorldConfigError(f"bad WorldConfig: {msg}")

        need(int(self.rows) >= 2 and int(self.cols) >= 2, f"grid must be at least 2x2, got {self.rows}x{self.cols}")
        for name in (
            "spacing_m",
            "dt_s",
            "speed_mps",
            "turn_drive_radps",
            "turn_inplace_radps",
            "timeout_s",
            "reach_m",
            "obstacle_range_m",
            "terrain_res_m",
            "lidar_step_deg",
            "robot_radius_m",
            "mass_kg",
            "force_per_A_N",
            "gps_tau_s",
            "lidar_height_m",
            "heading_tol_rad",
            "gps_gate_m",
            "imu_tilt_limit_rad",
            "imu_heading_gate_rad",
            "current_limit_A",
        ):
            v = getattr(self, name)
            need(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, f"{name} must be positive, got {v!r}")
        need(0 < self.lidar_fov_deg <= 360, f"lidar_fov_deg must be in (0, 360], got {self.lidar_fov_deg}")
        need(0 < self.front_window_deg <= self.lidar_fov_deg / 2, "front_window_deg must be in (0, fov/2]")
        need(int(self.obstacle_min_run) >= 1, f"obstacle_min_run must be >= 1, got {self.obstacle_min_run}")
        need(int(self.n_pedestrians) >= 0, f"n_pedestrians must be >= 0, got {self.n_pedestrians}")
        need(int(self.gps_period_ticks) >= 1, "gps_period_ticks must be >= 1")
        need(0 < self.gps_filter_alpha <= 1, "gps_filter_alpha must be in (0, 1]")
        need(int(self.truth_repeats) >= 1, "truth_repeats must be >= 1")
        need(self.timeout_s >= self.dt_s, "timeout_s must be at least one tick")
        need(
            min(self.gps_sigma_m, self.gps_white_m, self.lidar_noise_m, self.hill_height_m, self.undulation_m) >= 0,
            "noise levels and heights must be >= 0",
        )
        need(len(self.origin) == 2 and -90 <= self.origin[0] <= 90, f"origin must be (lat, lon), got {self.origin!r}")
        lo, hi = self.pedestrian_speed_mps
        need(0 < lo <= hi, f"pedestrian_speed_mps must be 0 < lo <= hi, got {self.pedestrian_speed_mps!r}")
        for z in self.root_zones:
            need(len(z) == 4, f"root zone must be (row0, row1, col0, col1), got {z!r}")
            r0, r1, c0, c1 = z
            need(
                0 <= r0 <= r1 < self.rows and 0 <= c0 <= c1 < self.cols,
                f"root zone {tuple(z)} is outside the {self.rows}x{self.cols} grid",
            )
        for name in ("road", "dirt_path"):
            need(len(getattr(self, name)) >= 2, f"{name} needs at least two (row, col) points")
        need(len(self.hill_ridge) == 2, "hill_ridge must be two (row, col) points")

    @classmethod
    def from_overrides(cls, **overrides) -> WorldConfig:
        """A config with defaults replaced by ``overrides``; unknown names raise a clear error."""
        known = {f.name for f in fields(cls)}
        for k in overrides:
            if k not in known:
                raise WorldConfigError(f"unknown WorldConfig field {k!r}")
        return cls(**overrides)

    def removed_cells(self) -> list[tuple[int, int]]:
        """The grid cells inside root zones (removed from the waypoint graph), sorted."""
        cells = set()
        for r0, r1, c0, c1 in self.root_zones:
            for r in range(int(r0), int(r1) + 1):
                for c in range(int(c0), int(c1) + 1):
                    cells.add((r, c))
        return sorted(cells)

    def waypoint_graph(self) -> WaypointGraph:
        """The park's waypoint grid: ``rows`` x ``cols`` at ``spacing_m``, root zones removed, placed at ``origin``."""
        return WaypointGraph.grid(
            self.rows,
            self.cols,
            self.spacing_m,
            removed=self.removed_cells(),
            origin=(self.origin[0], self.origin[1]),
            rotation_deg=self.rotation_deg,
        )

    def to_dict(self) -> dict:
        """JSON-friendly dict of all fields (tuples become lists)."""

        def conv(v):
            return [conv(x) for x in v] if isinstance(v, (tuple, list)) else v

        return {f.name: conv(getattr(self, f.name)) for f in fields(self)}
