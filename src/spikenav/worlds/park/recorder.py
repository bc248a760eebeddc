"""Recording the simulated robot: the park's tick tape as typed message streams.

Attach a :class:`StreamRecorder` to a world (``world.recorder = rec``) before its ``reset``;
every placement of the robot (reset, the carry back after a timeout) becomes a ``pose``
message, every tick of every leg one message per sensor (IMU, scan unless missing, fix every
``gps_period_ticks``, command, currents, odometry), and :meth:`StreamRecorder.plan` adds the
agent's plans. The stamps are integer nanoseconds on the recording's own clock: ticks exactly
``dt_s`` apart, the carry back after a timeout taking its simulated time. Replaying the streams
(:func:`spikenav.robot.replay.measure`) gives the same readings as the drive itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spikenav.robot.state import EX, EY, HPREV
from spikenav.robot.streams import (
    CmdStream,
    CurrentStream,
    FixStream,
    ImuStream,
    OdomStream,
    PlanStream,
    PoseStream,
    ScanStream,
    Streams,
)
from spikenav.robot.units import rpy_from_quats
from spikenav.worlds.park import indices as park_indices


@dataclass
class Chunk:
    """A stretch of a recording: the streams and the raw message fields a bag needs."""

    streams: Streams
    imu_quats: np.ndarray  # (n, 4) the IMU's orientation quaternions
    pose_quats: np.ndarray  # (m, 4) the pose messages' heading quaternions
    est_t: np.ndarray  # (n,) tick stamps
    est: np.ndarray  # (n, 3) the robot's estimate x, y, heading after each tick


class StreamRecorder:
    """Collects a simulated drive as :class:`~spikenav.robot.streams.Streams` (plus the true pose).

    Parameters
    ----------
    world : World
        The park (its tick period, beam count and timeout size the tape).

    Examples
    --------
    >>> from spikenav.worlds import make_world
    >>> from spikenav.worlds.park import StreamRecorder
    >>> world = make_world("park", seed=0, rows=4, cols=4, root_zones=(), n_pedestrians=0)
    >>> world.recorder = StreamRecorder(world)
    >>> start = world.reset(node=0)
    >>> result = world.drive([0, 1])
    >>> streams = world.recorder.streams()
    >>> len(streams.imu.t) == result.visits[0].ticks
    True
    """

    def __init__(self, world):
        cfg = world.robot_config
        self.dt_ns = int(round(cfg.dt_s * 1e9))
        self.clock_ns = 0
        self._t_world = world.sim_time_s
        n_ticks = cfg.timeout_ticks + 1
        self._tape = np.zeros((n_ticks, park_indices.N_TAPE))
        self._ranges = np.full((n_ticks, int(cfg.n_beams)), np.inf)
        self._lo = np.nextafter(np.float32(cfg.scan_min_m), np.float32(np.inf))
        self._hi = np.nextafter(np.float32(cfg.scan_max_m), np.float32(0))
        self._parts: list[dict] = []
        self._poses: list[tuple] = []
        self._plans: list[tuple[int, list[int]]] = []

    def tapes(self):
        """The tick tape and range buffer the leg kernel writes into."""
        return self._tape, self._ranges

    def __call__(self, event: str, data) -> None:
        """Record a world event: on ``pose`` the robot's pose at the recorder's clock, on ``leg`` the leg's ticks."""
        if event == "pose":
            world = data
            gap = world.sim_time_s - self._t_world
            if gap > 0:
                self.clock_ns += int(round(gap * 1e9))
            self._t_world = world.sim_time_s
            R = world._R
            self._poses.append((self.clock_ns, float(R[EX]), float(R[EY]), float(R[HPREV]), *world.pose_quat))
        elif event == "leg":
            world, _a, _b, _t0, visit = data
            self._leg(visit.ticks)
            self._t_world = world.sim_time_s

    def plan(self, nodes) -> None:
        """The agent's plan for the next drive (intent), stamped now."""
        self._plans.append((self.clock_ns, [int(v) for v in nodes]))

    def _leg(self, ticks: int) -> None:
        tp = self._tape[:ticks]
        t = self.clock_ns + self.dt_ns * np.arange(1, ticks + 1, dtype=np.int64)
        self.clock_ns += ticks * self.dt_ns
        ok = tp[:, park_indices.TP_SCAN] != park_indices.SCAN_MISSING
        ranges = self._ranges[:ticks][ok].astype(np.float32)
        hit = np.isfinite(ranges)
        np.clip(ranges, self._lo, self._hi, out=ranges, where=hit)
        ranges[tp[ok, park_indices.TP_SCAN] == park_indices.SCAN_ZERO] = 0.0
        fix = tp[:, park_indices.TP_FIX] > 0.5
        self._parts.append(
            {
                "imu": (t, tp[:, park_indices.TP_QX : park_indices.TP_QW + 1].copy()),
                "scan": (t[ok], ranges),
                "fix": (t[fix], tp[fix, park_indices.TP_FX].copy(), tp[fix, park_indices.TP_FY].copy()),
                "cmd": (t, tp[:, park_indices.TP_V].copy(), tp[:, park_indices.TP_W].copy()),
                "current": (t, tp[:, park_indices.TP_IL].copy(), tp[:, park_indices.TP_IR].copy()),
                "odom": (t, tp[:, park_indices.TP_ODO].copy()),
                "estimate": (
                    t,
                    tp[:, park_indices.TP_EX].copy(),
                    tp[:, park_indices.TP_EY].copy(),
                    tp[:, park_indices.TP_PSIM].copy(),
                ),
            }
        )

    def _cat(self, kind: str, k: int, dtype=np.float64, width: int | None = None):
        arrs = [p[kind][k] for p in self._parts]
        if not arrs:
            return np.zeros((0, width) if width else 0, dtype)
        return np.concatenate(arrs).astype(dtype, copy=False)

    def streams(self) -> Streams:
        """Everything recorded so far."""
        nb = self._ranges.shape[1]
        poses = np.asarray(self._poses, dtype=object).reshape(-1, 8)
        rpy = rpy_from_quats(self.imu_quats(), False)
        plan_nodes = [n for _, n in self._plans]
        offsets = np.concatenate([[0], np.cumsum([len(n) for n in plan_nodes], dtype=np.int64)]).astype(np.int64)
        return Streams(
            imu=ImuStream(t=self._cat("imu", 0, np.int64), roll=rpy[:, 0], pitch=rpy[:, 1], yaw=rpy[:, 2]),
            scan=ScanStream(t=self._cat("scan", 0, np.int64), ranges=self._cat("scan", 1, np.float32, nb)),
            fix=FixStream(t=self._cat("fix", 0, np.int64), x=self._cat("fix", 1), y=self._cat("fix", 2)),
            cmd=CmdStream(t=self._cat("cmd", 0, np.int64), v=self._cat("cmd", 1), w=self._cat("cmd", 2)),
            current=CurrentStream(
                t=self._cat("current", 0, np.int64), left=self._cat("current", 1), right=self._cat("current", 2)
            ),
            odom=OdomStream(t=self._cat("odom", 0, np.int64), v=self._cat("odom", 1)),
            pose=PoseStream(
                t=np.asarray(poses[:, 0], np.int64),
                x=np.asarray(poses[:, 1], float),
                y=np.asarray(poses[:, 2], float),
                yaw=np.asarray(poses[:, 3], float),
            ),
            plan=PlanStream(
                t=np.asarray([t for t, _ in self._plans], np.int64),
                offsets=offsets,
                nodes=np.asarray([v for n in plan_nodes for v in n], np.int64),
            ),
        )

    def drain(self) -> Chunk:
        """Everything recorded since the last drain, as a :class:`Chunk`; the recorder forgets it
        (so a long run is written out trial by trial instead of held in memory).
        """
        s = self.streams()
        chunk = Chunk(s, self.imu_quats(), self.pose_quats(), *self.estimates())
        self._parts, self._poses, self._plans = [], [], []
        return chunk

    def imu_quats(self) -> np.ndarray:
        """(n, 4) orientation quaternions (x, y, z, w) the simulated IMU reported."""
        return self._cat("imu", 1, np.float64, 4).reshape(-1, 4)

    def pose_quats(self) -> np.ndarray:
        """(n, 4) heading quaternions of the pose messages."""
        return np.asarray([p[4:] for p in self._poses], np.float64).reshape(-1, 4)

    def estimates(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_ns, (n, 3) x, y, heading) of the robot's own estimate after each tick."""
        return self._cat("estimate", 0, np.int64), np.column_stack([self._cat("estimate", k) for k in (1, 2, 3)])
