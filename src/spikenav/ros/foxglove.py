"""``ros run --mcap FILE`` / ``--live``: the node's run in the Foxglove log of ``spikenav train``.

The writer is the shared :class:`spikenav.io.foxglove_log.FoxgloveLog` (the same channels and
Foxglove schemas as training and ``learn-bag``); this sink feeds it from the live node: each
plan and its spike wave when planned, the raw scan and IMU messages as they arrive, then after
the trial the robot's estimates tick by tick, the driven path and the cost layers. Log times are the node's robot time (nanoseconds).
"""

from __future__ import annotations


class RosLogSink:
    """An :class:`~spikenav.agent.Agent` sink writing a :class:`FoxgloveLog` from a :class:`RosWorld`."""

    def __init__(self, log, world):
        self.log, self.world = log, world
        world.estimates = []  # the world appends (t_ns, x, y, heading) after every tick
        world.raw_sink = self.raw

    def raw(self, role: str, stamp_ns: int, msg) -> None:
        """A scan or IMU message as received, at its stamp on the node's clock."""
        t = max(int(stamp_ns) + self.world.pipe.offset_ns, 0)
        if role == "scan":
            self.log.scan(t, msg.header.frame_id, msg.angle_min, msg.angle_max, msg.ranges)
        elif role == "imu":
            o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
            self.log.imu(t, msg.header.frame_id, (o.x, o.y, o.z, o.w), (w.x, w.y, w.z), (a.x, a.y, a.z))

    def start(self, model) -> None:
        t = self.world.mono_ns
        self.log.waypoints(t)
        self.log.layers(t, model.layers)

    def plan(self, trial: int, plan) -> None:
        self.log.plan(self.world.mono_ns, plan.nodes, plan.first_spike)

    def trial(self, model, plan, driven, drive) -> None:
        import numpy as np

        est, self.world.estimates = self.world.estimates, []
        if est:
            a = np.asarray(est, dtype=np.float64)
            self.log.poses(a[:, 0].astype(np.int64), a[:, 1:4])
        t = self.world.mono_ns
        self.log.driven(t, driven)
        self.log.layers(t, model.layers)
