"""Typed message streams: one struct-of-arrays per topic, stamps in integer nanoseconds.

Every stream holds ``t`` (int64 ns, non-decreasing) and its fields in robot units, as numpy
arrays of one length; the compiled replay (:mod:`spikenav.robot.replay`) consumes them without
building a Python object per message. Adapters turn ROS messages into these
(:mod:`spikenav.formats.bags`); the simulated park writes them from its tick tape
(:mod:`spikenav.worlds.park.recorder`).

=========  ======================================  =========================================
stream     fields                                  ROS message it comes from
=========  ======================================  =========================================
imu        roll, pitch (nose up), yaw (CCW/east)   sensor_msgs/Imu orientation
scan       ranges (n, beams) float32               sensor_msgs/LaserScan
fix        x, y (local east/north m; NaN: none)    sensor_msgs/NavSatFix, nav_msgs/Odometry
current    left, right (A)                         jackal_msgs/Feedback drivers[0..1].current
odom       v (forward wheel speed, m/s)            nav_msgs/Odometry twist.linear.x
cmd        v, w (the robot's control ticks)        geometry_msgs/Twist
pose       x, y, yaw (estimate reset)              geometry_msgs/PoseWithCovarianceStamped
plan       nodes (waypoint ids, ``offsets``)       nav_msgs/Path (intent), goals
=========  ======================================  =========================================

Messages with equal stamps are taken in the order of :data:`KINDS` (a tick's IMU reading,
scan and fix before its command, its currents and odometry after, a reset or a new plan last).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
import numpy.typing as npt

from spikenav.core.errors import SpikenavError
from spikenav.robot.arrays import FloatArray, IntArray


class StreamError(SpikenavError, ValueError):
    """A message stream is malformed: fields of different lengths, stamps out of order."""


#: Stream kinds in their order within one stamp.
KINDS = ("imu", "scan", "fix", "cmd", "current", "odom", "pose", "plan")
K_IMU, K_SCAN, K_FIX, K_CMD, K_CURRENT, K_ODOM, K_POSE, K_PLAN = range(8)
#: The last IMU / odometry stamp (ns) before any message: the first one integrates nothing.
NO_STAMP = -(2**62)
#: The last IMU / odometry stamp right after the robot was placed: the first message after a
#: placement counts one control tick (``dt_s``), as the simulated robot's first tick does. Not
#: ``placement - dt`` compared against 0: a robot placed at time 0 then integrated no motion for
#: its first odometry, and one placed later as much as the stamps' gap (the sim stamps odometry
#: a quarter tick after the command), so a drive that starts straight ahead diverged.
PLACED_STAMP = NO_STAMP + 1


def _f64(n: int = 0) -> FloatArray:
    return field(default_factory=lambda: np.zeros(n))


def _i64(n: int = 0) -> IntArray:
    return field(default_factory=lambda: np.zeros(n, np.int64))


@dataclass
class _Stream:
    t: IntArray = _i64()

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            dtype = (
                np.int64 if f.name in ("t", "offsets", "nodes") else (np.float32 if f.name == "ranges" else np.float64)
            )
            setattr(self, f.name, np.ascontiguousarray(v, dtype=dtype))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def check(self, name: str) -> None:
        """Refuse fields of different lengths and stamps that go backwards.

        Raises
        ------
        StreamError
        """
        n = len(self)
        for f in fields(self):
            if f.name in ("offsets", "nodes"):
                continue
            if getattr(self, f.name).shape[0] != n:
                raise StreamError(
                    f"stream {name}: field {f.name} has {getattr(self, f.name).shape[0]} values, the stamps {n}"
                )
        if n > 1 and bool(np.any(np.diff(self.t) < 0)):
            k = int(np.argmax(np.diff(self.t) < 0)) + 1
            raise StreamError(
                f"stream {name}: timestamps out of order at message {k} ({self.t[k - 1]} ns then {self.t[k]} ns)"
            )


# Written out, not shared: one dataclass per message kind. Their field lists share a shape
# (arrays with defaults) but each names its own readings, which readers and mypy see.
@dataclass
class ImuStream(_Stream):
    """Orientation readings: roll (left side up), pitch (nose up), yaw (CCW from east), radians."""

    roll: FloatArray = _f64()
    pitch: FloatArray = _f64()
    yaw: FloatArray = _f64()


@dataclass
class ScanStream(_Stream):
    """LiDAR scans: ``ranges`` (n, beams), metres; 0 or NaN is no return, +inf nothing in range."""

    ranges: npt.NDArray[np.float32] = field(default_factory=lambda: np.zeros((0, 1), np.float32))


@dataclass
class FixStream(_Stream):
    """Position fixes in local east/north metres (NaN: no fix)."""

    x: FloatArray = _f64()
    y: FloatArray = _f64()


@dataclass
class CurrentStream(_Stream):
    """Driver currents (A), left and right."""

    left: FloatArray = _f64()
    right: FloatArray = _f64()


@dataclass
class OdomStream(_Stream):
    """Wheel odometry: forward speed (m/s)."""

    v: FloatArray = _f64()


@dataclass
class CmdStream(_Stream):
    """The robot's commands, one per control tick: v (m/s), w (rad/s)."""

    v: FloatArray = _f64()
    w: FloatArray = _f64()


@dataclass
class PoseStream(_Stream):
    """Estimate resets (the robot was placed or carried): x, y (m), yaw (rad)."""

    x: FloatArray = _f64()
    y: FloatArray = _f64()
    yaw: FloatArray = _f64()


@dataclass
class PlanStream(_Stream):
    """Intent: plan ``k`` is ``nodes[offsets[k]:offsets[k + 1]]`` (waypoint ids, start first)."""

    offsets: IntArray = field(default_factory=lambda: np.zeros(1, np.int64))
    nodes: IntArray = _i64()

    def plan(self, k: int) -> IntArray:
        """Waypoints of plan ``k``."""
        return self.nodes[self.offsets[k] : self.offsets[k + 1]]

    def check(self, name: str) -> None:
        """Check the stream's columns and that ``offsets`` delimit its plans; raises StreamError otherwise."""
        super().check(name)
        if self.offsets.shape[0] != len(self) + 1 or (len(self) and self.offsets[-1] != self.nodes.shape[0]):
            raise StreamError(f"stream {name}: offsets do not match the plans")


@dataclass
class Streams:
    """All streams of one drive (any may be empty)."""

    imu: ImuStream = field(default_factory=ImuStream)
    scan: ScanStream = field(default_factory=ScanStream)
    fix: FixStream = field(default_factory=FixStream)
    cmd: CmdStream = field(default_factory=CmdStream)
    current: CurrentStream = field(default_factory=CurrentStream)
    odom: OdomStream = field(default_factory=OdomStream)
    pose: PoseStream = field(default_factory=PoseStream)
    plan: PlanStream = field(default_factory=PlanStream)

    def check(self) -> None:
        """Check every stream (:meth:`_Stream.check`)."""
        for name in KINDS:
            getattr(self, name).check(name)

    def counts(self) -> dict[str, int]:
        """Messages per stream."""
        return {name: len(getattr(self, name)) for name in KINDS}

    def span_s(self) -> float:
        """Seconds from the first to the last stamp of any stream (0 when empty)."""
        ts = [getattr(self, k).t for k in KINDS if len(getattr(self, k))]
        if not ts:
            return 0.0
        return (max(int(t[-1]) for t in ts) - min(int(t[0]) for t in ts)) / 1e9

    def window(self, t0: int | None, t1: int | None) -> Streams:
        """The messages with ``t0 <= t < t1`` (None: unbounded), plans included."""
        out = Streams()
        for name in KINDS:
            st = getattr(self, name)
            a = 0 if t0 is None else int(np.searchsorted(st.t, t0, side="left"))
            b = len(st) if t1 is None else int(np.searchsorted(st.t, t1, side="left"))
            if name == "plan":
                base = st.offsets[a]
                setattr(
                    out,
                    name,
                    PlanStream(t=st.t[a:b], offsets=st.offsets[a : b + 1] - base, nodes=st.nodes[base : st.offsets[b]]),
                )
                continue
            setattr(out, name, type(st)(**{f.name: getattr(st, f.name)[a:b] for f in fields(st)}))
        return out

    @staticmethod
    def concat(parts: list[Streams]) -> Streams:
        """Streams of several drives one after the other (stamps kept)."""
        out = Streams()
        for name in KINDS:
            cls = type(getattr(out, name))
            items = [getattr(p, name) for p in parts]
            if name == "plan":
                nodes, offs, base = [], [np.zeros(1, np.int64)], 0
                for it in items:
                    nodes.append(it.nodes)
                    offs.append(it.offsets[1:] + base)
                    base += it.nodes.shape[0]
                setattr(
                    out,
                    name,
                    cls(
                        t=np.concatenate([it.t for it in items]) if items else np.zeros(0, np.int64),
                        offsets=np.concatenate(offs),
                        nodes=np.concatenate(nodes) if nodes else np.zeros(0, np.int64),
                    ),
                )
                continue
            kw = {}
            for f in fields(cls):
                arrs = [getattr(it, f.name) for it in items]
                kw[f.name] = np.concatenate(arrs) if arrs else getattr(getattr(out, name), f.name)
            setattr(out, name, cls(**kw))
        return out
