"""Write a simulated drive as a real bag: ROS 1 ``.bag`` or a ROS 2 bag (SQLite ``.db3`` or MCAP storage).

Topics (the defaults of :class:`spikenav.io.bag_topics.Topics`; stamps are the recording's clock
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

import numpy as np

from . import bag_types as BT
from .atomic import atomic_path
from .bag_topics import BagError, Topics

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
    parent = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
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
        self.ts = BT.typestore(self.ros1)
        self.msgs = BT.Messages(self.ts, self.ros1)
        self._conns: dict = {}

    def __enter__(self):
        if self.path.exists():
            raise BagError(f"{self.path} exists; choose another --bag")
        if self.ros1:
            from rosbags.rosbag1 import Writer

            self._ctx = atomic_path(self.path)
            tmp = self._ctx.__enter__()
            os.unlink(tmp)
        else:
            from rosbags.rosbag2 import StoragePlugin, Writer

            self._ctx = _atomic_dir(self.path)
            tmp = self._ctx.__enter__()
        try:
            if self.ros1:
                self._w = Writer(tmp)
            else:
                plugin = StoragePlugin.MCAP if self.fmt == "mcap" else StoragePlugin.SQLITE3
                self._w = Writer(tmp, version=9, storage_plugin=plugin)
            self._w.open()
        except BaseException as exc:
            self._ctx.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def __exit__(self, et, ev, tb):
        try:
            self._w.close()
        finally:
            self._ctx.__exit__(et, ev, tb)
        return False

    def write(self, topic: str, msg, t_ns: int) -> None:
        if not topic:
            return
        conn = self._conns.get(topic)
        if conn is None:
            conn = self._w.add_connection(topic, msg.__msgtype__, typestore=self.ts)
            self._conns[topic] = conn
        self._w.write(conn, int(t_ns), self.msgs.serialize(msg))


def write_drive(path: str | Path, recorder, graph, world_config, calibration: dict | None = None,
                fmt: str | None = None, topics: Topics = Topics(), robot_config=None) -> dict:
    """Write everything a :class:`~spikenav.robot.record.StreamRecorder` holds as a bag.

    Parameters
    ----------
    path : bag file (``ros1``) or directory (ROS 2)
    recorder : StreamRecorder
    graph : WaypointGraph (waypoint positions for plans; its origin for WGS84 fixes)
    world_config : WorldConfig (LiDAR geometry, GPS accuracy)
    calibration : dict of name -> Calibration, written as JSON on the calibration topic
        (with ``robot``: the robot's settings, so a replay uses the same reach, timeout and guards)
    fmt : ``ros1``, ``sqlite3`` or ``mcap`` (default from the file name)

    Returns
    -------
    dict
        Messages per topic, the format and the bag's duration in seconds.
    """
    from ..graph import enu_to_geodetic

    s = recorder.streams()
    tp = topics
    counts: dict[str, int] = {}
    e0 = EPOCH_NS
    c = world_config
    ang_min = -math.radians(c.lidar_fov_deg) / 2
    ang_inc = math.radians(c.lidar_step_deg)
    est_t, est = recorder.estimates()
    imu_q = recorder.imu_quats()
    pose_q = recorder.pose_quats()
    fix_ll = (enu_to_geodetic(np.column_stack([s.fix.x, s.fix.y]), graph.origin) if graph.origin is not None
              and len(s.fix) else None)
    est_q = [None] * len(est_t)
    from ..robot.units import yaw_quat

    with BagWriter(path, fmt, topics) as w:
        m = w.msgs
        events = []  # (t, order, writer)
        if calibration:
            doc = {k: v.to_dict() for k, v in calibration.items()}
            if robot_config is not None:
                doc["robot"] = robot_config.to_dict()
            text = json.dumps(doc, sort_keys=True)
            w.write(tp.calibration, m.string(text), e0)
            counts[tp.calibration] = 1
        for k in range(len(s.pose)):
            events.append((int(s.pose.t[k]), 6, ("pose", k)))
        for k in range(len(s.plan)):
            events.append((int(s.plan.t[k]), 7, ("plan", k)))
        # ticks: every stream in stamp order (the writers index by time; order within a stamp kept)
        i_scan = i_fix = 0
        nt = len(s.imu)
        ev = iter(sorted(events))
        nxt = next(ev, None)
        for k in range(nt):
            t = int(s.imu.t[k])
            while nxt is not None and nxt[0] < t:
                _write_event(w, m, tp, nxt, s, pose_q, graph, e0, counts)
                nxt = next(ev, None)
            te = e0 + t
            w.write(tp.imu, m.imu(te, imu_q[k]), te)
            if i_scan < len(s.scan) and int(s.scan.t[i_scan]) == t:
                w.write(tp.scan, m.scan(te, s.scan.ranges[i_scan], ang_min, ang_inc, 30.0, scan_time=c.dt_s), te)
                i_scan += 1
            if i_fix < len(s.fix) and int(s.fix.t[i_fix]) == t:
                fx, fy = float(s.fix.x[i_fix]), float(s.fix.y[i_fix])
                ok = math.isfinite(fx) and math.isfinite(fy)
                if fix_ll is not None:
                    lat, lon = (fix_ll[i_fix] if ok else (math.nan, math.nan))
                    w.write(tp.fix, m.navsatfix(te, lat, lon, ok, c.gps_sigma_m), te)
                w.write(tp.fix_local, m.odometry(te, fx, fy, (0.0, 0.0, 0.0, 1.0), 0.0, 0.0, child="gps"), te)
                i_fix += 1
            w.write(tp.cmd_vel, m.twist(s.cmd.v[k], s.cmd.w[k]), te)
            w.write(tp.feedback, m.feedback(te, s.current.left[k], s.current.right[k]), te)
            if est_q[k] is None:
                est_q[k] = yaw_quat(float(est[k, 2]))
            w.write(tp.odometry, m.odometry(te, est[k, 0], est[k, 1], est_q[k], s.odom.v[k], s.cmd.w[k]), te)
        while nxt is not None:
            _write_event(w, m, tp, nxt, s, pose_q, graph, e0, counts)
            nxt = next(ev, None)
        for name, n in ((tp.imu, nt), (tp.scan, len(s.scan)), (tp.fix_local, len(s.fix)), (tp.cmd_vel, nt),
                        (tp.feedback, nt), (tp.odometry, nt)):
            counts[name] = counts.get(name, 0) + n
        if fix_ll is not None:
            counts[tp.fix] = len(s.fix)
    return {"format": w.fmt, "path": str(path), "messages": counts, "duration_s": s.span_s()}


def _write_event(w, m, tp, event, s, pose_q, graph, e0, counts) -> None:
    t, _, (kind, k) = event
    te = e0 + t
    if kind == "pose":
        w.write(tp.initialpose, m.pose_cov(te, s.pose.x[k], s.pose.y[k], pose_q[k]), te)
        counts[tp.initialpose] = counts.get(tp.initialpose, 0) + 1
    else:
        nodes = s.plan.plan(k)
        w.write(tp.plan, m.path(te, graph.xy[nodes]), te)
        counts[tp.plan] = counts.get(tp.plan, 0) + 1
