"""Write a simulated drive as a real bag: ROS 1 ``.bag`` or a ROS 2 bag (SQLite ``.db3`` or MCAP storage).

Topics (the defaults of :class:`spikenav.formats.bags.topics.Topics`; stamps are the recording's clock
plus :data:`EPOCH_NS`, in the headers and as the bag's receive times)::

    /gx5/imu/data        sensor_msgs/Imu            every tick (orientation quaternion)
    scan                 sensor_msgs/LaserScan      every tick with a scan (270 deg, 0.5 deg beams;
                                                    ranges: the nearest return within obstacle range,
                                                    +inf beyond; a dead scan is all zeros)
    /fone_gps/fix        sensor_msgs/NavSatFix      every fix (WGS84 through the graph's origin;
                                                    status -1 and NaN for a dropout)
    odometry/gps         nav_msgs/Odometry          the same fixes in the local ENU frame "map"
    feedback             jackal_msgs/Feedback       every tick (float32 driver currents)
    odometry/filtered    nav_msgs/Odometry          every tick: the robot's estimate, wheel speed
    cmd_vel              geometry_msgs/Twist        every tick (the controller's command)
    initialpose          geometry_msgs/PoseWithCovarianceStamped   each placement of the robot
    plan                 nav_msgs/Path              each trial's planned path (intent)
    /spikenav/calibration  std_msgs/String          once: the run's sensor calibration (JSON)

A bag is written to a temporary name beside the target and renamed when complete.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from spikenav._util.atomic import atomic_path, temp_prefix
from spikenav.formats.bags import msgtypes
from spikenav.formats.bags.rosbags_io import bag_writer
from spikenav.formats.bags.topics import BagError, Topics

#: Added to the recording's clock so stamps look like wall-clock time (2023-11-14).
EPOCH_NS = 1_700_000_000 * 10**9
FORMATS = ("ros1", "sqlite3", "mcap")


def guess_format(path: str | Path, fmt: str | None) -> str:
    """``ros1`` for ``*.bag``, else ``sqlite3``, unless ``fmt`` says."""
    if fmt is not None:
        if fmt not in FORMATS:
            raise BagError(f"unknown bag format {fmt!r}; choose one of {', '.join(FORMATS)}")
        return fmt
    return "ros1" if str(path).endswith(".bag") else "sqlite3"


@contextmanager
def _atomic_dir(path: Path):
    """A temporary directory name beside ``path``, renamed to ``path`` on success."""
    path.parent.mkdir(parents=True, exist_ok=True)
    parent = Path(tempfile.mkdtemp(prefix=temp_prefix(path), suffix=".tmp", dir=path.parent))
    tmp = parent / path.name  # the bag writer creates it; its storage file takes the final name
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        shutil.rmtree(parent, ignore_errors=True)


class BagWriter:
    """Writes messages of the default topics into one bag (a context manager)."""

    def __init__(self, path: str | Path, fmt: str | None = None, topics: Topics = Topics()):
        self.path = Path(path)
        self.fmt = guess_format(self.path, fmt)
        self.ros1 = self.fmt == "ros1"
        self.topics = topics
        self.ts = msgtypes.typestore(self.ros1)
        self.msgs = msgtypes.Messages(self.ts, self.ros1)
        self._conns: dict = {}
        self._w: Any = None  # a rosbags writer (rosbags_io.bag_writer)

    def __enter__(self):
        if self.path.exists():
            raise BagError(f"{self.path} exists; choose another --bag")
        if self.ros1:
            self._ctx = atomic_path(self.path)
            tmp = self._ctx.__enter__()
            os.unlink(tmp)
        else:
            self._ctx = _atomic_dir(self.path)
            tmp = self._ctx.__enter__()
        try:
            self._w = bag_writer(tmp, self.fmt)
            self._w.open()
        except BaseException as exc:
            self._ctx.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def _writer(self) -> Any:
        if self._w is None:
            raise BagError(f"{self.path} is not open: write inside `with BagWriter(...)`")
        return self._w

    def __exit__(self, et, ev, tb):
        try:
            self._writer().close()
        finally:
            self._ctx.__exit__(et, ev, tb)
        return False

    def write(self, topic: str, msg, t_ns: int) -> None:
        """Write ``msg`` on ``topic`` at ``t_ns`` (connection added on first use); empty topic: skipped."""
        if not topic:
            return
        writer = self._writer()
        conn = self._conns.get(topic)
        if conn is None:
            conn = writer.add_connection(topic, msg.__msgtype__, typestore=self.ts)
            self._conns[topic] = conn
        writer.write(conn, int(t_ns), self.msgs.serialize(msg))


class DriveBag:
    """A simulated drive written as a bag chunk by chunk (a context manager).

    Its parameters repeat in :func:`write_drive`'s signature, which documents itself.

    Parameters
    ----------
    path : bag file (``ros1``) or directory (ROS 2)
    graph : WaypointGraph (waypoint positions for plans; its origin for WGS84 fixes)
    world_config : WorldConfig (LiDAR geometry, GPS accuracy)
    calibration : dict of name -> Calibration, written as JSON on the calibration topic
        (with ``robot``: the robot's settings, so a replay uses the same reach, timeout and guards)
    fmt : ``ros1``, ``sqlite3`` or ``mcap`` (default from the file name)
    robot_config : RobotConfig written with the calibration
    """

    def __init__(
        self,
        path,
        graph,
        world_config,
        calibration: dict | None = None,
        fmt: str | None = None,
        topics: Topics = Topics(),
        robot_config=None,
    ):
        self.w = BagWriter(path, fmt, topics)
        self.graph, self.c, self.tp = graph, world_config, topics
        self.calibration, self.robot_config = calibration, robot_config
        self.counts: dict[str, int] = {}
        self.t_first: int | None = None
        self.t_last: int | None = None

    def __enter__(self):
        self.w.__enter__()
        if self.calibration:
            doc = {k: v.to_dict() for k, v in self.calibration.items()}
            if self.robot_config is not None:
                doc["robot"] = self.robot_config.to_dict()
            self._put(self.tp.calibration, self.w.msgs.string(json.dumps(doc, sort_keys=True)), EPOCH_NS)
        return self

    def __exit__(self, et, ev, tb):
        return self.w.__exit__(et, ev, tb)

    def _put(self, topic, msg, t):
        if topic:
            self.w.write(topic, msg, t)
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def info(self) -> dict:
        """Messages per topic, the format, the path and the duration in seconds."""
        span = 0.0 if self.t_first is None or self.t_last is None else (self.t_last - self.t_first) / 1e9
        return {"format": self.w.fmt, "path": str(self.w.path), "messages": dict(self.counts), "duration_s": span}

    def write(self, chunk) -> None:
        """Write a :class:`~spikenav.worlds.park.recorder.Chunk` (everything since the previous one)."""
        from spikenav.core.graph import enu_to_geodetic
        from spikenav.robot.units import yaw_quat

        s, m, tp, c, e0 = chunk.streams, self.w.msgs, self.tp, self.c, EPOCH_NS
        ang_min = -math.radians(c.lidar_fov_deg) / 2
        ang_inc = math.radians(c.lidar_step_deg)
        fix_ll = (
            enu_to_geodetic(np.column_stack([s.fix.x, s.fix.y]), self.graph.origin)
            if self.graph.origin is not None and len(s.fix)
            else None
        )
        events = sorted(
            [(int(s.pose.t[k]), 6, "pose", k) for k in range(len(s.pose))]
            + [(int(s.plan.t[k]), 7, "plan", k) for k in range(len(s.plan))]
        )
        ev = iter(events)
        nxt = next(ev, None)
        i_scan = i_fix = 0
        for k in range(len(s.imu)):
            t = int(s.imu.t[k])
            while nxt is not None and nxt[0] < t:
                self._event(nxt, s, chunk.pose_quats)
                nxt = next(ev, None)
            te = e0 + t
            self._put(tp.imu, m.imu(te, chunk.imu_quats[k]), te)
            if i_scan < len(s.scan) and int(s.scan.t[i_scan]) == t:
                self._put(tp.scan, m.scan(te, s.scan.ranges[i_scan], ang_min, ang_inc, 30.0, scan_time=c.dt_s), te)
                i_scan += 1
            if i_fix < len(s.fix) and int(s.fix.t[i_fix]) == t:
                fx, fy = float(s.fix.x[i_fix]), float(s.fix.y[i_fix])
                ok = math.isfinite(fx) and math.isfinite(fy)
                if fix_ll is not None:
                    lat, lon = fix_ll[i_fix] if ok else (math.nan, math.nan)
                    self._put(tp.fix, m.navsatfix(te, lat, lon, ok, c.gps_sigma_m), te)
                self._put(tp.fix_local, m.odometry(te, fx, fy, (0.0, 0.0, 0.0, 1.0), 0.0, 0.0, child="gps"), te)
                i_fix += 1
            self._put(tp.cmd_vel, m.twist(s.cmd.v[k], s.cmd.w[k]), te)
            self._put(tp.feedback, m.feedback(te, s.current.left[k], s.current.right[k]), te)
            est = chunk.est[k]
            self._put(tp.odometry, m.odometry(te, est[0], est[1], yaw_quat(float(est[2])), s.odom.v[k], s.cmd.w[k]), te)
        while nxt is not None:
            self._event(nxt, s, chunk.pose_quats)
            nxt = next(ev, None)
        ts = [int(x.t[0]) for x in (s.imu, s.pose, s.plan) if len(x)] + [
            int(x.t[-1]) for x in (s.imu, s.pose, s.plan) if len(x)
        ]
        if ts:
            lo, hi = min(ts), max(ts)
            self.t_first = lo if self.t_first is None else min(self.t_first, lo)
            self.t_last = hi if self.t_last is None else max(self.t_last, hi)

    def _event(self, event, s, pose_q) -> None:
        t, _, kind, k = event
        te = EPOCH_NS + t
        if kind == "pose":
            self._put(self.tp.initialpose, self.w.msgs.pose_cov(te, s.pose.x[k], s.pose.y[k], pose_q[k]), te)
        else:
            self._put(self.tp.plan, self.w.msgs.path(te, self.graph.xy[s.plan.plan(k)]), te)


# Written out, not shared: DriveBag's parameters, spelled out so the signature documents itself.
def write_drive(
    path: str | Path,
    recorder,
    graph,
    world_config,
    calibration: dict | None = None,
    fmt: str | None = None,
    topics: Topics = Topics(),
    robot_config=None,
) -> dict:
    """Write everything a :class:`~spikenav.worlds.park.recorder.StreamRecorder` holds as one bag (see :class:`DriveBag`).

    Returns
    -------
    dict
        Messages per topic, the format, the path and the bag's duration in seconds.
    """
    with DriveBag(path, graph, world_config, calibration, fmt, topics, robot_config) as bag:
        bag.write(recorder.drain())
    return bag.info()
