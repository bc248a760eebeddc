"""``ros run --mcap FILE`` / ``--live``: the node's run in the Foxglove log of ``spikenav train``.

The writer is the shared :class:`spikenav.formats.foxglove.log.FoxgloveLog` (the same channels and
Foxglove schemas as training and ``learn-bag``); this sink feeds it from the live node: each
plan and its spike wave when planned, the raw scan and IMU messages as they arrive, then after
the trial the robot's estimates tick by tick, the driven path and the cost layers. Log times are the node's robot time (nanoseconds).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


class RosLogSink:
    """An :class:`~spikenav.learning.agent.Agent` sink writing a :class:`FoxgloveLog` from a :class:`RosWorld`.

    Raw messages are held until the next thing logged and then written in time order with the
    robot's estimates, so the log's times never go back.
    """

    def __init__(self, log, world):
        self.log, self.world = log, world
        world.estimates = []  # the world appends (t_ns, x, y, heading) after every tick
        world.raw_sink = self.raw
        self._raw: list = []  # (t_ns, role, msg) not logged yet

    def raw(self, role: str, stamp_ns: int, msg) -> None:
        """A scan or IMU message as received, at its stamp on the node's clock."""
        self._raw.append((min(max(int(stamp_ns) + self.world.pipe.offset_ns, 0), self.world.mono_ns), role, msg))

    def _log_raw(self, t: int, role: str, msg) -> None:
        if role == "scan":
            self.log.scan(t, msg.header.frame_id, msg.angle_min, msg.angle_max, msg.ranges)
        else:
            o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
            self.log.imu(t, msg.header.frame_id, (o.x, o.y, o.z, o.w), (w.x, w.y, w.z), (a.x, a.y, a.z))

    def _flush(self, estimates=()) -> None:
        """Every held raw message and ``estimates`` (t, x, y, heading), merged by time."""
        import numpy as np

        raw, self._raw = sorted(self._raw, key=lambda e: e[0]), []
        events = [(t, 0, (role, msg)) for t, role, msg in raw] + [(int(e[0]), 1, e[1:4]) for e in estimates]
        events.sort(key=lambda e: (e[0], e[1]))
        for t, kind, item in events:
            if kind == 0:
                self._log_raw(t, *item)
            else:
                self.log.poses(np.array([t], np.int64), np.asarray([item], np.float64))

    def start(self, model) -> None:
        """Log the waypoints and ``model``'s cost layers at the start of the run (after any held raw messages)."""
        t = self.world.mono_ns
        self._flush()
        self.log.waypoints(t)
        self.log.layers(t, model.layers)

    def plan(self, trial: int, plan) -> None:
        """Log trial ``trial``'s ``plan`` (its nodes and spike wave) at the node's robot time."""
        self._flush()
        self.log.plan(self.world.mono_ns, plan.nodes, plan.first_spike)

    def trial(self, model, plan, driven, drive) -> None:
        """Log a finished trial: the held raw messages and estimates by time, the ``driven`` path and ``model``'s layers."""
        est, self.world.estimates = self.world.estimates, []
        self._flush(est)
        t = self.world.mono_ns
        self.log.driven(t, driven)
        self.log.layers(t, model.layers)


def open_foxglove(opts: Any, graph, world, notice: Callable[[str], None]) -> tuple[Any, RosLogSink]:
    """The Foxglove log (``--mcap``, ``--live``) and the sink that feeds it the robot's messages.

    ``opts`` is the node's :class:`~spikenav.ros.ros1.node.NodeOptions` (``mcap``, ``live``,
    ``port`` are read); ``notice`` receives the line naming the WebSocket's address.
    """
    from spikenav.formats.foxglove.log import FoxgloveLog  # the MCAP / WebSocket writers: only when asked for

    flog = FoxgloveLog(graph, mcap=opts.mcap, live=opts.live, port=opts.port)
    if flog.port:
        notice(f"Foxglove WebSocket on ws://127.0.0.1:{flog.port}")
    return flog, RosLogSink(flog, world)


def keep_serving(port: int, summary, on_summary, notice: Callable[[str], None]) -> None:
    """``--live --keep``: the run is saved; serve its log until SIGINT, so a viewer can connect."""
    if on_summary is not None:
        on_summary(summary)
    notice(f"training done; the Foxglove WebSocket stays up on ws://127.0.0.1:{port} until interrupted (Ctrl-C)")
    try:
        while True:
            time.sleep(0.2)
    except KeyboardInterrupt:
        notice("interrupted; closing the Foxglove WebSocket")
