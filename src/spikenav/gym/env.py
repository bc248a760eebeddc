"""``gymnasium.make("spikenav/Park-v0", world=...)``: the park worlds as a Gymnasium environment.

The task is the paper's: get from a start waypoint to a goal waypoint while spending little
energy (motor charge), avoiding timeouts. ``import spikenav`` registers the id (see
:mod:`spikenav.gym.registration`); ``pip install spikenav[gym]`` brings Gymnasium.

>>> import gymnasium, spikenav  # doctest: +SKIP
>>> env = gymnasium.make("spikenav/Park-v0", world="park")  # doctest: +SKIP
>>> obs, info = env.reset(seed=0)  # doctest: +SKIP
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())  # doctest: +SKIP

Action modes (``action=``):

``"waypoint"`` (every world)
    ``Discrete(8)``: drive to the neighbouring waypoint in one of the 8 grid directions
    (N, NE, E, SE, S, SW, W, NW as rows/cols of the grid: 0 = row - 1, then clockwise), with the
    world's own waypoint controller. A direction with no waypoint or no edge leaves the robot
    where it is (reward -1). Observation: ``position`` (the robot's GPS+odometry estimate,
    metres), ``goal`` (metres), ``leg`` (the last leg's mean current [A], obstacle fraction,
    mean ``|pitch|+|roll|`` [rad], seconds). Reward: minus the leg's charge [A s], and -50 for
    a timeout. Terminated at the goal waypoint.
``"velocity"`` (the mujoco world)
    ``Box(-1, 1, (2,))``: (v, w) for one 0.1 s control tick, scaled to +/-2 m/s (the Jackal's
    top speed) and +/-2 rad/s. Observation:
    the sensor messages: ``gps`` (last fix, metres), ``imu`` (roll, pitch, yaw, 3 rates, 3
    accelerations), ``current_A`` (left, right), ``wheel_speed`` (left, right, rad/s), ``scan``
    (541 ranges, no return = range max) and ``goal``. Reward: metres gained toward the goal
    minus 0.01 x the charge of both motors. Terminated within ``reach_m`` of the goal.

``info`` holds the truth: the true pose, the waypoint the robot is at (waypoint mode), the goal
waypoint, the true distance to the goal and the surface under the robot.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, TypedDict

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("the Gymnasium environment needs gymnasium: pip install 'spikenav[gym]'") from exc

from spikenav.core.errors import SpikenavError
from spikenav.core.graph import NEIGHBOURS_8

if TYPE_CHECKING:  # the sensor messages exist only on the mujoco world, imported when one is built
    from spikenav.worlds.mujoco.sensors import DriveFeedback, Imu, LaserScan, NavSatFix

#: Waypoint-mode directions, clockwise from north: (drow, dcol).
DIRECTIONS = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1))
assert set(DIRECTIONS) == set(NEIGHBOURS_8)
TIMEOUT_PENALTY = 50.0
#: Velocity mode: an action of (1, 1) is (2 m/s, 2 rad/s), the Jackal's top speed.
VELOCITY_SCALE = np.array([2.0, 2.0])


class _Messages(TypedDict, total=False):
    """The latest message of each kind the velocity mode observes (the fix is kept apart)."""

    feedback: DriveFeedback
    imu: Imu
    scan: LaserScan


class GymEnvError(SpikenavError, ValueError):
    """The environment cannot be built as asked (unknown action mode, mode the world lacks)."""


class ParkEnv(gymnasium.Env):
    """A spikenav world as a Gymnasium environment (see the module notes).

    Parameters
    ----------
    world : str
        ``"park"``, ``"mujoco"`` or any name :func:`spikenav.worlds.make_world` knows.
    action : {"waypoint", "velocity"}
    world_seed : int
        Seed of the world's layout (``reset(seed=)`` seeds the episodes).
    max_steps : int, optional
        Truncate after this many steps (default 200 legs, or 3000 ticks = 300 s).
    **world_options
        Passed to :func:`~spikenav.worlds.make_world` (e.g. ``rows=5``, ``n_pedestrians=0``).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        world: str = "park",
        action: str = "waypoint",
        world_seed: int = 0,
        max_steps: int | None = None,
        **world_options,
    ):
        from spikenav.worlds import make_world

        if action not in ("waypoint", "velocity"):
            raise GymEnvError(f"action must be 'waypoint' or 'velocity', got {action!r}")
        self.world = make_world(world, seed=world_seed, **world_options)
        self.mode = action
        if action == "velocity" and not hasattr(self.world, "physics"):
            raise GymEnvError(f"velocity commands need a physics world (world='mujoco'); {world!r} drives whole legs")
        self.max_steps = int(max_steps if max_steps is not None else (200 if action == "waypoint" else 3000))
        c = self.world.config
        # positions: the terrain's extent plus a wide margin (GPS errors, a robot pushed off the map)
        lay = self.world.layout
        ny, nx = lay.heights.shape
        lo = np.array([lay.tg[0], lay.tg[1]]) - 100.0
        hi = np.array([lay.tg[0] + nx / lay.tg[2], lay.tg[1] + ny / lay.tg[2]]) + 100.0
        xy = spaces.Box(lo.astype(np.float32), hi.astype(np.float32), (2,), np.float32)
        # The boxes observations are clipped to, kept typed (a spaces.Dict's items are plain Spaces).
        self._xy_box = xy
        self._leg_box = spaces.Box(
            np.zeros(4, np.float32),
            np.array([c.current_limit_A * 4, 1.0, math.pi, c.timeout_s + 1], np.float32),
            (4,),
            np.float32,
        )
        self._n_beams = 0
        if action == "waypoint":
            self.action_space = spaces.Discrete(len(DIRECTIONS))
            self.observation_space = spaces.Dict({"position": xy, "goal": xy, "leg": self._leg_box})
        else:
            s = self.world.physics.sensors
            n = self._n_beams = len(s._local)
            self.range_max = float(s.range_max)
            self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
            big = np.array([4.0, 4.0, 4.0, 50.0, 50.0, 50.0, 500.0, 500.0, 500.0], np.float32)
            self.observation_space = spaces.Dict(
                {
                    "gps": xy,
                    "goal": xy,
                    "imu": spaces.Box(-big, big, (9,), np.float32),
                    "current_A": spaces.Box(0.0, 100.0, (2,), np.float32),
                    "wheel_speed": spaces.Box(-100.0, 100.0, (2,), np.float32),
                    "scan": spaces.Box(0.0, self.range_max, (n,), np.float32),
                }
            )
        g = self.world.graph
        from scipy.sparse.csgraph import connected_components

        _, self._component = connected_components(
            g.to_csr_matrix(np.ones(g.n_edges)), directed=True, connection="strong"
        )
        self.goal = -1
        self._steps = 0

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode at a random waypoint with a random reachable goal; return ``(observation, info)``."""
        super().reset(seed=seed)
        g, rng = self.world.graph, self.np_random
        start = int(rng.integers(g.n_nodes))
        same = np.flatnonzero((self._component == self._component[start]) & (np.arange(g.n_nodes) != start))
        if len(same) == 0:
            raise GymEnvError("the start waypoint has no other waypoint it can reach")
        self.goal = int(same[rng.integers(len(same))])
        self.world.reset(seed=int(rng.integers(2**31)), node=start)
        self._steps = 0
        self._leg: np.ndarray = np.zeros(4, np.float32)
        if self.mode == "velocity":
            self._msgs: _Messages = {}
            self._fix: NavSatFix | None = None
            self._read(self.world.physics.sense(self.world.config.dt_s))
            if self._fix is None:
                self._fix = self.world.physics.sensors.gps(self.world.config.dt_s)
            self._dist = self._true_distance()
        return self._obs(), self._info()

    def step(self, action):
        """Apply ``action`` (a direction or a velocity); return ``(obs, reward, terminated, truncated, info)``."""
        self._steps += 1
        if self.mode == "waypoint":
            reward, terminated = self._step_waypoint(int(action))
        else:
            reward, terminated = self._step_velocity(np.asarray(action, dtype=np.float64))
        truncated = not terminated and self._steps >= self.max_steps
        return self._obs(), float(reward), bool(terminated), bool(truncated), self._info()

    # ------------------------------------------------------------------ modes
    def _step_waypoint(self, action: int) -> tuple[float, bool]:
        w, g = self.world, self.world.graph
        if not self.action_space.contains(action):
            raise GymEnvError(f"action must be an integer in [0, 8), got {action!r}")
        r, c = g.cell(w.robot_node)
        dr, dc = DIRECTIONS[action]
        try:
            target = g.node((r + dr, c + dc))
        except SpikenavError:
            target = -1
        if target < 0 or target not in g.neighbours(w.robot_node):
            return -1.0, False
        res = w.drive([w.robot_node, target])
        v = res.visits[0]
        leg = np.nan_to_num(np.array([v.current_mean_A, v.obstacle_fraction, v.slope_mean_rad, v.seconds]), nan=0.0)
        self._leg = np.clip(leg, self._leg_box.low, self._leg_box.high).astype(np.float32)
        reward = -float(v.charge_As) - (TIMEOUT_PENALTY if res.timed_out else 0.0)
        return reward, w.robot_node == self.goal

    def _step_velocity(self, a: np.ndarray) -> tuple[float, bool]:
        w = self.world
        dt = w.config.dt_s
        a = np.clip(a, -1.0, 1.0) * VELOCITY_SCALE
        w.physics.act(float(a[0]), float(a[1]), dt)
        w._clock += dt
        self._read(w.physics.sense(dt))
        d = self._true_distance()
        fb = self._msgs["feedback"]
        reward = (self._dist - d) - 0.01 * sum(fb.current_A) * dt
        self._dist = d
        return reward, d < w.config.reach_m

    def _read(self, msgs) -> None:
        from spikenav.worlds.mujoco.sensors import DriveFeedback, Imu, LaserScan, NavSatFix

        for m in msgs:
            if isinstance(m, DriveFeedback):
                self._msgs["feedback"] = m
            elif isinstance(m, Imu):
                self._msgs["imu"] = m
            elif isinstance(m, LaserScan):
                self._msgs["scan"] = m
            elif isinstance(m, NavSatFix):
                self._fix = m

    def _true_distance(self) -> float:
        x, y, _ = self.world.robot_pose
        gx, gy = self.world.graph.xy[self.goal]
        return math.hypot(gx - x, gy - y)

    # ------------------------------------------------------------------ observation, info
    def _obs(self) -> dict:
        goal = np.asarray(self.world.graph.xy[self.goal], np.float32)
        if self.mode == "waypoint":
            return {"position": self._xy(self.world.position_estimate), "goal": goal, "leg": self._leg.copy()}
        from spikenav.worlds.mujoco.sensors import quat_to_rpy

        imu, fb = self._msgs["imu"], self._msgs["feedback"]
        scan = self._msgs.get("scan")
        n = self._n_beams
        assert self._fix is not None  # reset() reads a fix or takes one
        ranges = (
            np.full(n, self.range_max)
            if scan is None
            else np.clip(np.nan_to_num(scan.ranges, posinf=self.range_max), 0.0, self.range_max)
        )
        return {
            "gps": self._xy((self._fix.east_m, self._fix.north_m)),
            "goal": goal,
            "imu": np.array(
                [*quat_to_rpy(imu.orientation), *imu.angular_velocity, *imu.linear_acceleration], np.float32
            ),
            "current_A": np.maximum(np.array(fb.current_A, np.float32), 0.0),
            "wheel_speed": np.array(fb.measured_velocity, np.float32),
            "scan": ranges.astype(np.float32),
        }

    def _xy(self, xy) -> np.ndarray:
        box = self._xy_box
        return np.clip(np.nan_to_num(np.asarray(xy, np.float64)), box.low, box.high).astype(np.float32)

    def _info(self) -> dict:
        w = self.world
        x, y, psi = w.robot_pose
        return {
            "pose": (x, y, psi),
            "node": int(w.robot_node) if self.mode == "waypoint" else None,
            "goal": int(self.goal),
            "distance_m": self._true_distance(),
            "surface": w.surface(x, y),
            "sim_time_s": w.sim_time_s,
        }
