"""``spikenav ros2 sim``: the simulated park and robot as a ROS 2 participant, on ``/clock`` time.

The park is ``spikenav ros sim``'s (:class:`spikenav.ros.ros1.simworld.SimWorld`: the same world,
ticks and message contents, built as ROS 2 Jazzy messages), on the topics of a Clearpath
ROS 2 Jackal (:mod:`spikenav.ros.ros2.topics`). Each 10 Hz tick it publishes the tick's sensors,
``/clock``, waits for the command (``cmd_vel``, or its own controller toward the last
``goal_pose`` as a stand-in for Nav2), moves, then publishes the motion messages and TF:
``odom -> base_link`` with every odometry message on ``/tf`` and ``map -> odom`` (identity:
the park's odometry is in the map frame) once on ``/tf_static`` (transient local), so a node
can take its pose from GPS, TF or both.

Lock-step as ``spikenav ros sim``: the first tick waits (at most ``--wait`` s) for a reader
of ``/clock``; a tick waits 0.2 s for a command, 5 s while a controller is driving.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from spikenav.ros.ros1.sim import CMD_TIMEOUT_S, LOCKSTEP_HOLD_S, LOCKSTEP_WAIT_S, run_stopping_on_signals
from spikenav.ros.ros2 import dds, msgs
from spikenav.ros.ros2.topics import Ros2Topics, parse_ros2_topics

#: What the park publishes, by role (the position's three sources all).
SIM_ROLES = ("scan", "feedback", "imu", "fix", "odometry")


def _drive_feedback(current: float = 0.0, measured_speed: float = 0.0):
    return msgs.DriveFeedback(current=float(current), measured_velocity=float(measured_speed))


#: role -> message factory, as :class:`~spikenav.ros.ros1.simworld.SimWorld` builds them
CLASSES = {
    "imu": msgs.Imu,
    "scan": msgs.LaserScan,
    "fix": msgs.NavSatFix,
    "fix_accuracy": msgs.Float32,
    "feedback": msgs.Feedback,
    "drive_feedback": _drive_feedback,
    "odometry": msgs.Odometry,
    "initialpose": msgs.PoseWithCovarianceStamped,
}


@dataclass
class Ros2SimOptions:
    """What `spikenav ros2 sim` runs: the world and seed, topic map and namespace, faults and limits."""

    world: str = "park"
    seed: int = 0
    topics: Ros2Topics = field(default_factory=lambda: parse_ros2_topics({}))
    namespace: str = ""
    faults: str | None = None
    duration: float | None = None
    realtime: float | None = None
    wait_s: float = 15.0
    write_model: str | None = None
    calibration_drives: int | None = None  # the park's own drives before the first tick (default train's 40)


def _notice(line: str) -> None:
    print(f"spikenav ros2 sim: {line}", file=sys.stderr, flush=True)


def run_ros2_sim(opts: Ros2SimOptions) -> dict:
    """Run the simulator until interrupted or ``duration``; a summary.

    Raises
    ------
    DdsError, WorldConfigError, FaultConfigError
    """
    from spikenav.ros.ros1.simworld import SimWorld

    sim = SimWorld(opts.world, opts.seed, faults=opts.faults)
    if opts.calibration_drives is not None:  # fewer: a quicker start, the park then differs from `train`'s
        sim.config.calibration_drives = int(opts.calibration_drives)
    if opts.write_model:
        sim.start_model().save(opts.write_model)
        return {"model": str(opts.write_model), "waypoints": sim.graph.n_nodes}
    node = Ros2SimNode(sim, opts)
    try:
        return node.run()
    finally:
        node.bus.close()


class Ros2SimNode:
    """Writers of the park's streams, the command readers and the tick loop."""

    def __init__(self, sim, opts: Ros2SimOptions):
        self.sim, self.opts = sim, opts
        t = opts.topics
        self.bus = dds.Bus(opts.namespace)
        self.pub = {r: self.bus.writer(t.name(r), msgs.TYPES[t.type_of(r)], dds.SENSOR) for r in SIM_ROLES}
        self.tf_pub = self.bus.writer(t.name("tf"), msgs.TFMessage, dds.DEFAULT)
        self.tf_static = self.bus.writer(t.name("tf_static"), msgs.TFMessage, dds.LATCHED)
        self.pose_pub = self.bus.writer(t.name("initialpose"), msgs.PoseWithCovarianceStamped, dds.LATCHED)
        self.clock_pub = self.bus.writer(t.name("clock"), msgs.Clock, dds.DEFAULT)
        self.cmd_type = msgs.TYPES[t.type_of("cmd_vel")]
        self.cmd_pub = self.bus.writer(t.name("cmd_vel"), self.cmd_type, dds.DEFAULT)
        self.cmd_reader = self.bus.reader(t.name("cmd_vel"), self.cmd_type, dds.SENSOR)
        self.goal_reader = self.bus.reader(t.name("goal"), msgs.PoseStamped, dds.SENSOR)
        self._cmd, self._cmd_t = (0.0, 0.0), -1e9
        self._goal: tuple[float, float] | None = None
        self.commands = 0
        self.published = {r: 0 for r in SIM_ROLES}
        self.stopping = False

    def _take_commands(self) -> bool:
        """Read what arrived on ``cmd_vel`` and ``goal_pose``; whether a command or goal came."""
        new = False
        for g in self.goal_reader.take(N=100):
            if isinstance(g, msgs.PoseStamped):  # not a writer's dispose/unregister notice
                self._goal, new = (g.pose.position.x, g.pose.position.y), True
        for m in self.cmd_reader.take(N=100):
            if self._goal is not None or not isinstance(m, self.cmd_type):
                continue  # our own stand-in's commands
            tw = m.twist if isinstance(m, msgs.TwistStamped) else m
            if not isinstance(tw, msgs.Twist):  # cmd_type is one of the two
                continue
            self._cmd, self._cmd_t, new = (tw.linear.x, tw.angular.z), self.sim.time_s, True
            self.commands += 1
        return new

    def _wait_command(self, readings, answered: bool) -> tuple[tuple[float, float], bool]:
        if self.opts.realtime is None:
            deadline = time.monotonic() + (LOCKSTEP_HOLD_S if answered else LOCKSTEP_WAIT_S)
            got = self._take_commands()
            while not got and time.monotonic() < deadline and not self.stopping:
                time.sleep(0.0005)
                got = self._take_commands()
        else:
            got = self._take_commands()
        if self._goal is not None:
            v, w = self.sim.command_toward(*self._goal, readings)
            self._publish_cmd(v, w)
            return (v, w), got
        if self.sim.time_s - self._cmd_t > CMD_TIMEOUT_S:
            return (0.0, 0.0), got
        return self._cmd, got

    def _publish_cmd(self, v: float, w: float) -> None:
        tw = msgs.Twist(linear=msgs.Vector3(x=v), angular=msgs.Vector3(z=w))
        if self.cmd_type is msgs.TwistStamped:
            self.cmd_pub.write(
                msgs.TwistStamped(
                    header=msgs.Header(stamp=msgs.stamp(self.sim.time_ns), frame_id="base_link"), twist=tw
                )
            )
        else:
            self.cmd_pub.write(tw)

    def _send(self, items) -> None:
        f = self.opts.topics.frames
        for role, stamp, msg in items:
            if role not in self.pub:
                continue  # fix_accuracy: no such stream on a ROS 2 Jackal
            msg.header.stamp = msgs.stamp(stamp)
            self.pub[role].write(msg)
            self.published[role] += 1
            if role == "odometry":  # the TF a robot's localisation publishes with it
                p = msg.pose.pose
                self.tf_pub.write(
                    msgs.TFMessage(
                        transforms=[
                            msgs.TransformStamped(
                                header=msgs.Header(stamp=msgs.stamp(stamp), frame_id=f["odom"]),
                                child_frame_id=f["base"],
                                transform=msgs.Transform(
                                    translation=msgs.Vector3(x=p.position.x, y=p.position.y), rotation=p.orientation
                                ),
                            )
                        ]
                    )
                )

    def _wait_for_node(self) -> bool:
        deadline = time.monotonic() + self.opts.wait_s
        _notice(
            f"lock-step: waiting for a node to read {self.opts.topics.name('clock')} (at most {self.opts.wait_s:g} s)"
        )
        while time.monotonic() < deadline and not self.stopping:
            if self.clock_pub.get_matched_subscriptions():
                time.sleep(1.0)  # its other readers are created with it
                return True
            time.sleep(0.05)
        return False

    def run(self) -> dict:
        """Run the simulation until done or signalled (SIGINT/SIGTERM); returns its summary."""
        return run_stopping_on_signals(self._run, self._on_stop)

    def _on_stop(self, signum, frame) -> None:
        self.stopping = True

    def _run(self) -> dict:
        sim, f = self.sim, self.opts.topics.frames
        sim.start()
        dt = int(round(sim.world.config.dt_s * 1e9))
        pose = sim.initialpose_message(CLASSES)
        pose.header.stamp = msgs.stamp(sim.time_ns)
        self.pose_pub.write(pose)
        self.tf_static.write(
            msgs.TFMessage(
                transforms=[
                    msgs.TransformStamped(
                        header=msgs.Header(stamp=msgs.stamp(sim.time_ns), frame_id=f["map"]), child_frame_id=f["odom"]
                    )
                ]
            )
        )
        self.clock_pub.write(msgs.Clock(clock=msgs.stamp(sim.time_ns)))
        answered = self._wait_for_node() if self.opts.realtime is None else False
        wall0, t_start, ticks = time.monotonic(), sim.time_s, 0
        while not self.stopping:
            if self.opts.duration is not None and sim.time_s - t_start >= self.opts.duration:
                break
            stamp = sim.time_ns + dt
            readings = sim.sense()
            self._send(sim.sensor_messages(readings, stamp, CLASSES))
            self.clock_pub.write(msgs.Clock(clock=msgs.stamp(stamp)))
            (v, w), answered = self._wait_command(readings, answered)
            il, ir, wheel = sim.act(v, w)
            sim.after_act(il, ir, wheel)
            self._send(sim.motion_messages(il, ir, wheel, w, stamp, CLASSES))
            ticks += 1
            if self.opts.realtime is not None:
                lag = wall0 + (sim.time_s - t_start) / self.opts.realtime - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
        x, y, _ = sim.pose
        return {
            "ticks": ticks,
            "sim_seconds": sim.time_s - t_start,
            "wall_s": time.monotonic() - wall0,
            "published": dict(self.published),
            "commands": self.commands,
            "pose": [x, y],
            "domain": dds.domain_id(),
            "namespace": self.bus.namespace,
        }
