"""Read a ROS 1 or ROS 2 bag (SQLite or MCAP) into the robot's typed message streams.

Each mapped topic (:mod:`spikenav.formats.bags.topics`) is read with ``rosbags`` (no ROS install),
checked for its message type, and turned into a :mod:`spikenav.robot.streams` stream in robot
units. Stamps are the header stamps (the bag's receive time for header-less messages such as
``geometry_msgs/Twist`` or a zero stamp). Topics not mapped are ignored. Fixes come from the
local-frame topic when the bag has it, else from ``NavSatFix`` through the local frame's origin.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spikenav.core.layers import Calibration
from spikenav.formats.bags import msgtypes
from spikenav.formats.bags.check import check_bag
from spikenav.formats.bags.rosbags_io import open_reader
from spikenav.formats.bags.topics import BagError, TopicMap
from spikenav.robot import streams as robot_streams
from spikenav.robot.units import rpy_from_quats, yaw_of

#: Accepted message types per stream.
EXPECTED = {
    "imu": (msgtypes.IMU,),
    "scan": (msgtypes.SCAN,),
    "fix": (msgtypes.NAVSATFIX,),
    "fix_local": (msgtypes.ODOMETRY,),
    "feedback": (msgtypes.FEEDBACK,),
    "odometry": (msgtypes.ODOMETRY,),
    "cmd_vel": (msgtypes.TWIST, "geometry_msgs/msg/TwistStamped"),
    "initialpose": (msgtypes.POSE_COV,),
    "plan": (msgtypes.PATH,),
    "goal": (msgtypes.POSE_STAMPED,),
    "calibration": (msgtypes.STRING,),
}


@dataclass
class BagData:
    """What a bag gave: the streams, the goals, a calibration if it carried one, and notes."""

    path: str
    streams: robot_streams.Streams
    goals: tuple[np.ndarray, np.ndarray] = (np.zeros(0, np.int64), np.zeros((0, 2)))
    calibration: dict | None = None
    #: Robot settings the recording carried (RobotConfig fields; train --bag writes them).
    robot: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    topics: dict[str, str] = field(default_factory=dict)
    messages: dict[str, int] = field(default_factory=dict)
    duration_s: float = 0.0


def _stamp(msg, t_bag: int) -> int:
    h = getattr(msg, "header", None)
    if h is None:
        return int(t_bag)
    s = int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)
    return s if s > 0 else int(t_bag)


def _open(path: Path):
    check_bag(path)  # stat before open, SQLite schema, container lengths and CRCs (bag_check)
    ts = msgtypes.typestore(False)  # outside the try: a missing rosbags is an ImportError, not a damaged bag
    try:
        reader = open_reader(path, ts)
    except Exception as exc:  # rosbags raises several kinds for damaged files
        raise BagError(
            f"{path}: not a readable bag ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'damaged'})"
        ) from None
    return reader


def read_bag(path: str | Path, tmap: TopicMap, graph) -> BagData:
    """Streams of one bag.

    Parameters
    ----------
    path : a ``.bag`` file or a ROS 2 bag directory
    tmap : TopicMap
    graph : WaypointGraph (node positions for plans and goals; its origin for NavSatFix)

    Raises
    ------
    BagError
        Unreadable or truncated bag, a mapped topic of the wrong or an unknown type, no position
        source, a topic named in the mapping but not in the bag, stamps out of order.
    """
    path = Path(path)
    reader = _open(path)
    try:
        return _read(reader, path, tmap, graph)
    except BagError:
        raise
    except Exception as exc:  # a message that does not deserialize: a damaged or mislabelled bag
        raise BagError(
            f"{path}: cannot read its messages ({type(exc).__name__}: "
            f"{str(exc).splitlines()[0] if str(exc) else 'damaged'})"
        ) from None
    finally:
        reader.close()


def _read(reader, path: Path, tmap: TopicMap, graph) -> BagData:
    t = tmap.topics
    in_bag: dict[str, list] = {}
    # Graph names: a relative mapping name ("scan") is the root namespace's "/scan", which is how
    # `rosbag record` writes it, so names are compared without their leading slash.
    for c in reader.connections:
        in_bag.setdefault(c.topic.lstrip("/"), []).append(c)
    data = BagData(path=str(path), streams=robot_streams.Streams())
    conns: dict[str, list] = {}
    for key, types in EXPECTED.items():
        name = getattr(t, key)
        if not name:
            continue
        name = name.lstrip("/")
        if name not in in_bag:
            if key in tmap.explicit:
                raise BagError(
                    f"{path}: topic {name!r} ({key}) named in the mapping is not in the bag; "
                    f"the bag has: {', '.join(sorted(in_bag)) or 'no topics'}"
                )
            continue
        cs = in_bag[name]
        for c in cs:
            if c.msgtype not in types:
                raise BagError(f"{path}: topic {name!r} ({key}) has type {c.msgtype}, expected {' or '.join(types)}")
        conns[key] = cs
        data.topics[key] = cs[0].topic  # as the bag names it
    if "fix_local" not in conns and "fix" not in conns:
        raise BagError(
            f"{path}: no position fixes: neither {t.fix!r} (NavSatFix) nor {t.fix_local!r} (local "
            f"Odometry) is in the bag (map other names with --topics)"
        )
    if "fix_local" in conns:
        conns.pop("fix", None)
        data.topics.pop("fix", None)
    for key in ("imu", "feedback", "scan"):
        if key not in conns:
            data.notes.append(
                f"no {key} topic ({getattr(t, key) or 'unmapped'}): "
                f"{ {'imu': 'slope', 'feedback': 'current', 'scan': 'obstacle'}[key] } not measured"
            )
    cols: dict[str, dict[str, list]] = {}
    for key, cs in conns.items():
        got = cols.setdefault(key, {})
        stamps = got.setdefault("t", [])
        n = 0
        for conn, t_bag, raw in reader.messages(connections=cs):
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception as exc:
                raise BagError(
                    f"{path}: topic {conn.topic!r}: unknown or undecodable message type "
                    f"{conn.msgtype} ({type(exc).__name__})"
                ) from None
            stamps.append(_stamp(msg, t_bag))
            _take(key, msg, got)
            n += 1
        data.messages[data.topics[key]] = n
        ts = np.asarray(stamps, np.int64)
        if ts.size > 1 and bool(np.any(np.diff(ts) < 0)):
            k = int(np.argmax(np.diff(ts) < 0)) + 1
            raise BagError(
                f"{path}: topic {data.topics[key]!r}: timestamps out of order at message {k} "
                f"({ts[k - 1]} ns then {ts[k]} ns)"
            )
    data.streams = _streams(cols, tmap, graph, path, data)
    data.duration_s = data.streams.span_s()
    return data


def _take(key: str, msg, got: dict) -> None:
    if key == "imu":
        o = msg.orientation
        got.setdefault("q", []).append((o.x, o.y, o.z, o.w))
    elif key == "scan":
        got.setdefault("ranges", []).append(np.asarray(msg.ranges, np.float32))
    elif key == "fix":
        ok = int(msg.status.status) >= 0
        got.setdefault("ll", []).append((msg.latitude, msg.longitude) if ok else (math.nan, math.nan))
    elif key in ("fix_local", "odometry"):
        p = msg.pose.pose.position
        got.setdefault("xy", []).append((p.x, p.y))
        got.setdefault("v", []).append(msg.twist.twist.linear.x)
    elif key == "feedback":
        d = msg.drivers
        if len(d) < 2:
            raise BagError("a jackal_msgs/Feedback message has fewer than two drivers")
        got.setdefault("lr", []).append((float(d[0].current), float(d[1].current)))
    elif key == "cmd_vel":
        tw = getattr(msg, "twist", msg)
        got.setdefault("vw", []).append((tw.linear.x, tw.angular.z))
    elif key == "initialpose":
        p = msg.pose.pose
        got.setdefault("pose", []).append(
            (p.position.x, p.position.y, yaw_of((p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)))
        )
    elif key == "plan":
        got.setdefault("xy", []).append(
            np.asarray([(ps.pose.position.x, ps.pose.position.y) for ps in msg.poses], float).reshape(-1, 2)
        )
    elif key == "goal":
        got.setdefault("xy", []).append((msg.pose.position.x, msg.pose.position.y))
    elif key == "calibration":
        got.setdefault("text", []).append(msg.data)


def _nodes_at(graph, xy: np.ndarray, what: str, path) -> np.ndarray:
    """Waypoint ids at positions (nearest within 0.5 m: a plan names waypoints)."""
    if len(xy) == 0:
        return np.zeros(0, np.int64)
    d = np.linalg.norm(graph.xy[None, :, :] - xy[:, None, :], axis=2)
    idx = np.argmin(d, axis=1)
    if bool(np.any(d[np.arange(len(xy)), idx] > 0.5)):
        raise BagError(f"{path}: a {what} pose is not on any waypoint of the model (more than 0.5 m away)")
    return idx.astype(np.int64)


#: Streams whose messages are rows of numbers: topic -> (column, Streams field, stream, its fields).
_ROW_STREAMS = {
    "feedback": ("lr", "current", robot_streams.CurrentStream, ("left", "right")),
    "cmd_vel": ("vw", "cmd", robot_streams.CmdStream, ("v", "w")),
    "initialpose": ("pose", "pose", robot_streams.PoseStream, ("x", "y", "yaw")),
}


def _streams(cols, tmap: TopicMap, graph, path, data: BagData) -> robot_streams.Streams:
    s = robot_streams.Streams()
    c = cols.get("imu")
    if c and c["t"]:
        rpy = rpy_from_quats(np.asarray(c["q"], np.float64).reshape(-1, 4), tmap.imu_upside_down)
        s.imu = robot_streams.ImuStream(t=c["t"], roll=rpy[:, 0], pitch=rpy[:, 1], yaw=rpy[:, 2])
    c = cols.get("scan")
    if c and c["t"]:
        width = max(r.shape[0] for r in c["ranges"])
        rr = np.full((len(c["ranges"]), width), np.inf, np.float32)
        for k, r in enumerate(c["ranges"]):
            rr[k, : r.shape[0]] = r
        s.scan = robot_streams.ScanStream(t=c["t"], ranges=rr)
    if "fix_local" in cols and cols["fix_local"]["t"]:
        xy = np.asarray(cols["fix_local"]["xy"], float).reshape(-1, 2)
        s.fix = robot_streams.FixStream(t=cols["fix_local"]["t"], x=xy[:, 0], y=xy[:, 1])
    elif "fix" in cols and cols["fix"]["t"]:
        from spikenav.core.graph import geodetic_to_enu

        origin = tmap.origin or graph.origin
        if origin is None:
            raise BagError(f"{path}: NavSatFix fixes need the local frame's origin: give [frame] origin in --topics")
        ll = np.asarray(cols["fix"]["ll"], float).reshape(-1, 2)
        ok = np.all(np.isfinite(ll), axis=1)
        xy = np.full((len(ll), 2), np.nan)
        if ok.any():
            xy[ok] = geodetic_to_enu(ll[ok], origin)
        s.fix = robot_streams.FixStream(t=cols["fix"]["t"], x=xy[:, 0], y=xy[:, 1])
    for topic, (key, attr, stream, names) in _ROW_STREAMS.items():
        c = cols.get(topic)
        if c and c["t"]:
            rows = np.asarray(c[key], float).reshape(-1, len(names))
            setattr(s, attr, stream(t=c["t"], **{name: rows[:, k] for k, name in enumerate(names)}))
    c = cols.get("odometry")
    if c and c["t"]:
        s.odom = robot_streams.OdomStream(t=c["t"], v=c["v"])
    c = cols.get("plan")
    if c and c["t"]:
        nodes = [_nodes_at(graph, xy, "plan", path) for xy in c["xy"]]
        offsets = np.concatenate([[0], np.cumsum([len(n) for n in nodes])]).astype(np.int64)
        s.plan = robot_streams.PlanStream(
            t=c["t"], offsets=offsets, nodes=np.concatenate(nodes) if nodes else np.zeros(0, np.int64)
        )
    c = cols.get("goal")
    if c and c["t"]:
        xy = np.asarray(c["xy"], float).reshape(-1, 2)
        data.goals = (np.asarray(c["t"], np.int64), _nodes_at(graph, xy, "goal", path))
    c = cols.get("calibration")
    if c and c["t"]:
        try:
            raw = json.loads(c["text"][-1])
            data.calibration = {k: Calibration(**raw[k]) for k in ("current", "obstacle", "slope")}
            data.robot = dict(raw.get("robot") or {})
        except (ValueError, KeyError, TypeError) as exc:
            raise BagError(f"{path}: the calibration message is not a spikenav calibration ({exc})") from None
    return s
