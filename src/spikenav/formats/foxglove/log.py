"""A Foxglove log of the robot: an MCAP file and/or a live WebSocket, with the Foxglove schemas.

:class:`FoxgloveLog` is the reusable writer (the training loop, ``learn-bag`` and the live ROS
node call it). Channels, all with ``foxglove.*`` schemas, log times in nanoseconds::

    /robot/gps          foxglove.LocationFix     the robot's position (WGS84, through the map's origin)
    /robot/pose         foxglove.PoseInFrame     the robot's estimate in the local ENU frame "map"
    /tf                 foxglove.FrameTransforms map -> base_link
    /tf_static          foxglove.FrameTransforms base_link -> each sensor frame (logged once)
    /waypoints          foxglove.SceneUpdate     one sphere per waypoint (logged once)
    /plan/spike_wave    foxglove.SceneUpdate     each plan's wave: a sphere per neuron that fired,
                                                 coloured and labelled by its first-spike time
    /plan/path          foxglove.PosesInFrame    each planned path
    /drive/path         foxglove.PosesInFrame    each driven path (waypoints entered)
    /layers/NAME        foxglove.SceneUpdate     after each trial, each cost layer in frame "map": one
                                                 line per directed edge along the real edge (the
                                                 waypoints' rotated lattice), drawn on its right so
                                                 both directions show, green (1) to red (10); the
                                                 edge's value in its entity's metadata (NAME:
                                                 current, obstacle, slope, blocked)
    /scan, /imu         foxglove.LaserScan, JSON the raw scan and IMU messages (the live node)

Every frame named (``map``, ``base_link``, the sensor frames of :mod:`spikenav.robot.frames`)
is placed by ``/tf`` or ``/tf_static``.

The robot pose is logged at most ``pose_hz`` times a second of the run (default 2). The MCAP is
written to a temporary name and renamed when closed.
"""

from __future__ import annotations

import json
import math
import os
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import numpy as np

from spikenav._util.atomic import atomic_path
from spikenav.core.errors import SpikenavError
from spikenav.formats.foxglove import sdk
from spikenav.formats.foxglove.scenes import (
    edge_lines,
    layer_scene,
    location_fix,
    path_poses,
    pose,
    robot_pose,
    sensor_transforms,
    spike_wave_scene,
    timestamp,
    waypoint_scene,
)

CHANNELS = (
    "/robot/gps",
    "/robot/pose",
    "/tf",
    "/tf_static",
    "/waypoints",
    "/plan/spike_wave",
    "/plan/path",
    "/drive/path",
)
#: JSON schema of the ``/imu`` channel (Foxglove has no IMU schema): sensor_msgs/Imu's fields.
_VEC = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
IMU_SCHEMA = {
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
        "frame_id": {"type": "string"},
        "orientation": {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}},
        "angular_velocity": _VEC,
        "linear_acceleration": _VEC,
    },
}


#: How far (m) each direction's line is drawn to the right of its edge.
EDGE_OFFSET_M = 0.3


class FoxgloveLog:
    """Log robot runs for Foxglove.

    Parameters
    ----------
    graph : WaypointGraph (waypoint positions; ``origin`` for WGS84; ``shape`` for layer grids)
    mcap : path of the MCAP file to write (None: none)
    live : also serve the log on a Foxglove WebSocket
    host, port : where the WebSocket listens (port 0: any free one; see :attr:`port`)
    pose_hz : most robot poses logged per second of the run

    Raises
    ------
    SpikenavError
        ``mcap`` exists, or foxglove-sdk is not installed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.core.graph import WaypointGraph
    >>> from spikenav.formats.foxglove import FoxgloveLog
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.mcap"
    >>> log = FoxgloveLog(WaypointGraph.grid(2, 2), mcap=path)
    >>> log.waypoints(0)
    >>> log.close()
    >>> path.stat().st_size > 0, log.counts["/waypoints"]
    (True, 1)
    """

    def __init__(
        self,
        graph,
        mcap=None,
        live: bool = False,
        host: str = "127.0.0.1",
        port: int = 8765,
        pose_hz: float = 2.0,
        layers=("current", "obstacle", "slope", "blocked"),
    ):
        foxglove, channels = sdk.foxglove(), sdk.channels()
        self.graph = graph
        self.ctx = foxglove.Context()
        self.mcap = Path(mcap) if mcap else None
        if self.mcap is not None and self.mcap.exists():
            raise SpikenavError(f"{self.mcap} exists; choose another MCAP file")
        self._atomic: AbstractContextManager[str] | None = None
        self.writer = None
        if self.mcap is not None:
            self._atomic = atomic_path(self.mcap)
            tmp = self._atomic.__enter__()
            os.unlink(tmp)
            self.writer = foxglove.open_mcap(tmp, context=self.ctx)
        self.server = None
        if live:  # the SDK's server on a loopback port, behind a bridge speaking both subprotocols
            from spikenav.formats.foxglove.websocket import SubprotocolBridge

            sdk_server = foxglove.start_server(host="127.0.0.1", port=0, context=self.ctx)
            self.server = SubprotocolBridge(sdk_server, host=host, port=int(port))
        self.port = self.server.port if self.server is not None else None
        self.ch: dict[str, Any] = {  # the SDK's typed channels, one class per message type
            "/robot/gps": channels.LocationFixChannel("/robot/gps", context=self.ctx),
            "/robot/pose": channels.PoseInFrameChannel("/robot/pose", context=self.ctx),
            "/tf": channels.FrameTransformsChannel("/tf", context=self.ctx),
            "/tf_static": channels.FrameTransformsChannel("/tf_static", context=self.ctx),
            "/waypoints": channels.SceneUpdateChannel("/waypoints", context=self.ctx),
            "/plan/spike_wave": channels.SceneUpdateChannel("/plan/spike_wave", context=self.ctx),
            "/plan/path": channels.PosesInFrameChannel("/plan/path", context=self.ctx),
            "/drive/path": channels.PosesInFrameChannel("/drive/path", context=self.ctx),
        }
        self.layer_names = tuple(layers)
        for name in self.layer_names:
            self.ch[f"/layers/{name}"] = channels.SceneUpdateChannel(f"/layers/{name}", context=self.ctx)
        self.counts = {k: 0 for k in self.ch}
        self._log_ns = 0  # the newest log time so far
        self.pose_period_ns = int(1e9 / pose_hz) if pose_hz > 0 else 0
        self._last_pose: int | None = None
        self._xy = np.asarray(graph.xy, float)
        self._framed: dict = {}  # frames placed on /tf_static so far

    # -- helpers
    def _log(self, topic: str, msg, t_ns: int) -> None:
        # The log time is when the message was recorded, so it never goes back: a raw message
        # that arrives after something later was logged keeps its stamp in the message only.
        self._log_ns = max(self._log_ns, int(t_ns))
        self.ch[topic].log(msg, log_time=self._log_ns)
        self.counts[topic] += 1

    def _latlon(self, xy: np.ndarray) -> np.ndarray | None:
        if self.graph.origin is None:
            return None
        from spikenav.core.graph import enu_to_geodetic

        return enu_to_geodetic(np.asarray(xy, float).reshape(-1, 2), self.graph.origin)

    # -- what is logged
    def waypoints(self, t_ns: int) -> None:
        """One sphere per waypoint, labelled (row, col)."""
        labels = [f"{tuple(self.graph.cell(i))}" for i in range(len(self._xy))]
        self._log("/waypoints", waypoint_scene(self._xy, labels, t_ns), t_ns)
        self._static_frames(t_ns)

    def _static_frames(self, t_ns: int, frames: dict | None = None) -> None:
        from spikenav.robot.frames import SENSOR_FRAMES

        frames = SENSOR_FRAMES if frames is None else frames
        self._framed.update(frames)
        self._log("/tf_static", sensor_transforms(frames, t_ns), t_ns)

    def _placed(self, frame_id: str, t_ns: int) -> None:
        """A raw message's frame gets a transform: an unknown one is put on ``base_link`` (its
        mounting is not known here), so the viewer can still draw it.
        """
        if frame_id not in self._framed and frame_id not in ("map", "base_link"):
            self._static_frames(t_ns, {frame_id: (0.0, 0.0, 0.0)})

    def poses(self, t_ns: np.ndarray, xyh: np.ndarray, force: bool = False) -> None:
        """The robot's estimate over time (local pose, transform, WGS84 fix), thinned to ``pose_hz``."""
        t_ns = np.asarray(t_ns, np.int64)
        if len(t_ns) == 0:
            return
        keep = []
        last = self._last_pose
        for k, t in enumerate(t_ns):
            if force or last is None or t - last >= self.pose_period_ns:
                keep.append(k)
                last = int(t)
        self._last_pose = last
        if not keep:
            return
        sel = np.asarray(xyh, float)[keep]
        ll = self._latlon(sel[:, :2])
        for j, k in enumerate(keep):
            t = int(t_ns[k])
            x, y, h = sel[j]
            if not (math.isfinite(x) and math.isfinite(y)):
                continue
            h = h if math.isfinite(h) else 0.0
            pose_msg, tf_msg = robot_pose(x, y, h, t)
            self._log("/robot/pose", pose_msg, t)
            self._log("/tf", tf_msg, t)
            if ll is not None:
                self._log("/robot/gps", location_fix(ll[j, 0], ll[j, 1], t), t)

    def plan(self, t_ns: int, nodes, first_spike: np.ndarray) -> None:
        """A plan: its path and its spike wave (first-spike time of every neuron that fired)."""
        self._log("/plan/path", path_poses(self._xy[list(nodes)], t_ns), t_ns)
        self._log("/plan/spike_wave", spike_wave_scene(self._xy, first_spike, t_ns), t_ns)

    def driven(self, t_ns: int, nodes) -> None:
        """The waypoints a drive entered."""
        self._log("/drive/path", path_poses(self._xy[list(nodes)], t_ns), t_ns)

    def layers(self, t_ns: int, layers) -> None:
        """Each cost layer in frame ``map``: a line along each directed edge, on its right,
        coloured green (cost 1) to red (10); the values in the entity's metadata.
        """
        g = self.graph
        lines = edge_lines(self._xy[g.edge_src], self._xy[g.edge_dst], EDGE_OFFSET_M)
        for name in self.layer_names:
            if name in layers.names:
                self._log(f"/layers/{name}", layer_scene(name, lines, np.asarray(layers[name], float), t_ns), t_ns)

    def scan(self, t_ns: int, frame_id: str, start_angle: float, end_angle: float, ranges) -> None:
        """A raw LiDAR scan in its own frame (no returns as inf, as the scan reads)."""
        self._placed(frame_id, t_ns)
        if "/scan" not in self.ch:
            self.ch["/scan"] = sdk.channels().LaserScanChannel("/scan", context=self.ctx)
            self.counts["/scan"] = 0
        self._log(
            "/scan",
            sdk.messages().LaserScan(
                timestamp=timestamp(t_ns),
                frame_id=frame_id,
                pose=pose(0.0, 0.0),
                start_angle=float(start_angle),
                end_angle=float(end_angle),
                ranges=[float(r) for r in ranges],
            ),
            t_ns,
        )

    def imu(self, t_ns: int, frame_id: str, q, gyro, acc) -> None:
        """A raw IMU reading: orientation (x, y, z, w), angular velocity, linear acceleration."""
        self._placed(frame_id, t_ns)
        if "/imu" not in self.ch:
            foxglove = sdk.foxglove()
            schema = foxglove.Schema(name="spikenav.Imu", encoding="jsonschema", data=json.dumps(IMU_SCHEMA).encode())
            self.ch["/imu"] = foxglove.Channel("/imu", schema=schema, message_encoding="json", context=self.ctx)
            self.counts["/imu"] = 0
        msg = {
            "timestamp": {"sec": int(t_ns // 1_000_000_000), "nsec": int(t_ns % 1_000_000_000)},
            "frame_id": frame_id,
            "orientation": dict(zip("xyzw", map(float, q))),
            "angular_velocity": dict(zip("xyz", map(float, gyro))),
            "linear_acceleration": dict(zip("xyz", map(float, acc))),
        }
        self._log("/imu", msg, t_ns)

    def close(self) -> None:
        """Finish the MCAP (renamed into place) and stop the server."""
        self._finish(keep=True)

    def abort(self) -> None:
        """Stop without keeping the MCAP (an error ended the run)."""
        self._finish(keep=False)

    def _finish(self, keep: bool) -> None:
        if self.server is not None:
            self.server.stop()
            self.server = None
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        if self._atomic is not None:  # set with the writer: renamed into place, or (an exception) removed
            if keep:
                self._atomic.__exit__(None, None, None)
            else:
                self._atomic.__exit__(SpikenavError, SpikenavError("aborted"), None)
            self._atomic = None
