"""``spikenav ros sim``: the simulated park and robot as a ROS 1 node, on simulated time.

Each control tick (``dt``, 10 Hz) the node

1. takes the latest command (``cmd_vel``, or the controller's own command toward the last
   ``move_base_simple/goal``; a command older than 0.5 s of sim time stops the robot, like
   the Jackal's base controller),
2. steps the park's physics and sensors one tick (:mod:`spikenav.ros.ros1.simworld`),
3. publishes the tick's sensor messages stamped inside the tick, at the rates of ``ros.md``,
4. publishes ``/tf`` (``map -> odom -> base_link``; the sensor frames on ``/tf_static``, latched)
   and ``/clock`` at the end of the tick (``/use_sim_time`` is set on the master).

The messages look like a robot's: the IMU's angular velocity is the rate between consecutive
orientations and its linear acceleration gravity at that orientation plus the wheels' forward
and centripetal acceleration; the scan's range_max is the Jackal LiDAR's (20 m; the
park casts to its 2 m obstacle range and reports no return beyond).

Lock-step (the default) starts when a node subscribes to every stream (at most ``--wait``
seconds; ``--strict``: however long). The next tick starts when a ``cmd_vel`` arrives; without one it
starts after 0.2 s of wall time, or after 5 s while a controller is driving (it answered the
last tick: a node planning and learning between trials loses no tick, so the park moves as
in-process training moves it). A controller on sim time thus runs as fast as both processes
can go and never misses a tick. ``--strict`` waits for every command however long; ``--realtime F`` instead runs the clock at
F times real time. At its start the node publishes where the park put the robot on
``initialpose`` (latched), as an operator would in rviz.

Fault injection for tests and demos: ``--faults`` (the park's sensor faults: NaN fixes,
GPS jumps, IMU spikes, ...), ``--silence ROLE@T[+D]`` (a sensor stops publishing at sim second T, for D seconds)
and ``--time-jump T:S`` (the clock is set S seconds back at sim second T).
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from types import FrameType
from typing import TypeVar

from spikenav.ros.ros1 import master as ros_master
from spikenav.ros.ros1.rospy_lib import genpy, msg_class, rosbag, rospy
from spikenav.ros.ros1.sim_options import SimOptions
from spikenav.ros.ros1.topics import SIM_ROLES

T = TypeVar("T")

LOCKSTEP_WAIT_S = 0.2
#: How long lock-step waits while a controller is driving (it answered the last tick): a node
#: planning and learning between trials, as in-process training does with the world paused.
LOCKSTEP_HOLD_S = 5.0
#: How long lock-step waits for the rest of a node's subscriptions once it listens to /clock.
NODE_GRACE_S = 1.0


def rospy_shutdown() -> bool:
    """Whether rospy is shutting down."""
    return rospy().is_shutdown()


CMD_TIMEOUT_S = 0.5


def run_stopping_on_signals(body: Callable[[], T], on_stop: Callable[[int, FrameType | None], None]) -> T:
    """``body()`` with ``on_stop`` handling SIGINT and SIGTERM meanwhile (the main thread only;
    Python delivers signals there), the previous handlers restored afterwards.
    """
    if threading.current_thread() is not threading.main_thread():
        return body()
    previous = {sig: signal.signal(sig, on_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return body()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _notice(line: str) -> None:
    print(f"spikenav ros sim: {line}", file=sys.stderr, flush=True)


def run_sim_node(opts: SimOptions) -> dict | None:
    """Run the simulator node until interrupted (or ``opts.duration``); a summary dict.

    Parameters
    ----------
    opts : SimOptions

    Returns
    -------
    dict or None
        What was published (or, with ``opts.write_model``, the model file written).

    Raises
    ------
    MasterUnreachableError, SimOptionError, WorldConfigError, FaultConfigError

    Examples
    --------
    A minute of simulated park on the ROS master of ``ROS_MASTER_URI`` (skipped here: it needs one):

    >>> from spikenav.ros.ros1 import SimOptions, run_sim_node
    >>> summary = run_sim_node(SimOptions(duration=60.0))  # doctest: +SKIP
    """
    from spikenav.ros.ros1.simworld import SimWorld

    uri = ros_master.master_uri()
    if not opts.write_model:
        ros_master.wait_for_master(uri, opts.wait_s)
        _set_param(uri, "/use_sim_time", True)  # before anything else: nodes read it when they start
    sim = SimWorld(opts.world, opts.seed, faults=opts.faults, repeats=opts.rates)
    if opts.write_model:
        sim.start_model().save(opts.write_model)
        return {"model": str(opts.write_model), "waypoints": sim.graph.n_nodes}
    node = SimNode(sim, opts, uri)
    try:
        return node.run()
    finally:
        node.close()


class SimNode:
    """The ROS side of the simulator: publishers, the command subscriber, the clock loop."""

    def __init__(self, sim, opts: SimOptions, uri: str):
        from spikenav.ros.ros1.link import message_classes

        Twist, PoseStamped = msg_class("geometry_msgs/Twist"), msg_class("geometry_msgs/PoseStamped")
        self.sim, self.opts, self.uri = sim, opts, uri
        _set_param(uri, "/use_sim_time", True)
        rospy().init_node("spikenav_sim", disable_signals=True, disable_rostime=True, disable_rosout=True)
        classes = message_classes()
        self.classes = classes
        t = opts.topics
        self.pub = {
            role: rospy().Publisher(t.name(role), classes[role], queue_size=200, tcp_nodelay=True) for role in SIM_ROLES
        }
        self.pose_pub = rospy().Publisher(t.name("initialpose"), classes["initialpose"], queue_size=1, latch=True)
        self.clock_pub = rospy().Publisher(
            "/clock", msg_class("rosgraph_msgs/Clock"), queue_size=10, tcp_nodelay=True, latch=True
        )
        TFMessage = msg_class("tf2_msgs/TFMessage")
        self._tf_classes = (TFMessage, msg_class("geometry_msgs/TransformStamped"))
        self.tf_pub = rospy().Publisher("/tf", TFMessage, queue_size=100, tcp_nodelay=True)
        self.tf_static_pub = rospy().Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        self._cmd_lock = threading.Condition()
        self._cmd = (0.0, 0.0)
        self._cmd_t = -1e9
        self._cmd_new = False
        self._answered = False  # the last tick got its command in time
        self._goal: tuple[float, float] | None = None
        self.commands = 0
        self.cmd_pub = rospy().Publisher(t.name("cmd_vel"), Twist, queue_size=10, tcp_nodelay=True)
        rospy().Subscriber(t.name("cmd_vel"), Twist, self._on_cmd, queue_size=10, tcp_nodelay=True)
        rospy().Subscriber(t.name("goal"), PoseStamped, self._on_goal, queue_size=10, tcp_nodelay=True)
        self._bag = None
        if opts.record:
            self._bag = rosbag().Bag(opts.record, "w")
        self.watch = ros_master.MasterWatch(uri, self._on_master_event)
        self.watch.start()
        self.published = {role: 0 for role in SIM_ROLES}
        self.clock_offset = 0  # ns: minus the sum of the backward jumps so far
        self._jumps = list(opts.time_jumps)
        self.stopping = False  # SIGINT/SIGTERM: finish the tick, close the bag, return

    def _on_stop_signal(self, signum, frame) -> None:
        # A KeyboardInterrupt could land inside a bag write and leave the bag unindexed: the
        # first signal only asks the loop to stop after its tick; a second one interrupts.
        if self.stopping:
            raise KeyboardInterrupt
        self.stopping = True

    def _on_master_event(self, line: str) -> None:
        if "is back" in line:
            _set_param(self.uri, "/use_sim_time", True)
        _notice(line)

    def _on_cmd(self, msg) -> None:
        if self._goal is not None:
            return  # our own stand-in's commands
        with self._cmd_lock:
            self._cmd = (float(msg.linear.x), float(msg.angular.z))
            self._cmd_t = self.sim.time_s
            self._cmd_new = True
            self.commands += 1
            self._cmd_lock.notify_all()

    def _on_goal(self, msg) -> None:
        with self._cmd_lock:
            self._goal = (float(msg.pose.position.x), float(msg.pose.position.y))
            self._cmd_new = True
            self._cmd_lock.notify_all()

    def _wait_command(self, readings) -> tuple[float, float]:
        with self._cmd_lock:
            if self.opts.realtime is None:
                hold = math.inf if self.opts.strict else LOCKSTEP_HOLD_S if self._answered else LOCKSTEP_WAIT_S
                deadline = time.monotonic() + hold
                while not self._cmd_new and not rospy_shutdown() and not self.stopping:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._cmd_lock.wait(min(left, 0.5))
            self._answered = self._cmd_new
            self._cmd_new = False
            goal, cmd, cmd_t = self._goal, self._cmd, self._cmd_t
        if goal is not None:  # stand in for move_base: the shared controller toward the goal
            v, w = self.sim.command_toward(*goal, readings)
            self._publish_cmd(v, w)
            return v, w
        if self.sim.time_s - cmd_t > CMD_TIMEOUT_S:
            return 0.0, 0.0
        return cmd

    def _publish_cmd(self, v: float, w: float) -> None:
        m = msg_class("geometry_msgs/Twist")()
        m.linear.x, m.angular.z = float(v), float(w)
        self.cmd_pub.publish(m)

    def _send(self, msgs) -> None:
        for role, stamp, msg in msgs:
            silent = self.opts.silence.get(role)
            if silent is not None and silent[0] * 1e9 <= stamp < silent[1] * 1e9:
                continue
            t = self._clock_t(stamp)
            if hasattr(msg, "header"):
                msg.header.stamp = t
            self.pub[role].publish(msg)
            self.published[role] += 1
            if self._bag is not None:
                self._bag.write(self.pub[role].resolved_name, msg, t=t)

    def _publish_tf(self, msg, pub) -> None:
        pub.publish(msg)
        if self._bag is not None:
            self._bag.write(pub.resolved_name, msg, t=msg.transforms[0].header.stamp)

    def _clock(self, t_ns: int) -> None:
        c = msg_class("rosgraph_msgs/Clock")()
        c.clock = self._clock_t(t_ns)
        self.clock_pub.publish(c)

    def _wait_for_node(self) -> bool:
        """Lock-step starts with its node: wait until every stream has a subscriber (True); once a
        node listens to ``/clock``, for at most 1 s more (it may map fewer topics); with no node at
        all, for at most ``--wait`` seconds (``--strict``: however long).
        """
        strict = self.opts.strict
        _notice("lock-step: waiting for a node to subscribe" + ("" if strict else f" (at most {self.opts.wait_s:g} s)"))
        deadline = time.monotonic() + self.opts.wait_s
        grace = False
        while not rospy().is_shutdown() and not self.stopping:
            if all(p.get_num_connections() > 0 for p in [self.clock_pub, *self.pub.values()]):
                return True
            if not strict:
                if not grace and self.clock_pub.get_num_connections() > 0:
                    grace = True
                    deadline = min(deadline, time.monotonic() + NODE_GRACE_S)
                if time.monotonic() > deadline:
                    return False
            time.sleep(0.05)
        return False

    def run(self) -> dict:
        """Tick until shut down, SIGINT/SIGTERM or ``duration``: sensors and ``/clock`` at the tick's
        stamp, wait for the command, move, then the tick's driver feedback and odometry (the park's
        order).
        """
        return run_stopping_on_signals(self._run, self._on_stop_signal)

    def _run(self) -> dict:
        self.sim.start()
        dt = int(round(self.sim.world.config.dt_s * 1e9))
        wall0 = time.monotonic()
        t_start = self.sim.time_s
        ticks = 0
        pose = self.sim.initialpose_message(self.classes)
        pose.header.stamp = self._clock_t(self.sim.time_ns)
        self.pose_pub.publish(pose)
        self._publish_tf(
            self.sim.static_tf_message(self._clock_t(self.sim.time_ns), *self._tf_classes), self.tf_static_pub
        )
        self._clock(self.sim.time_ns)  # all latched: a node that comes later still gets them
        if self.opts.realtime is None:
            # with its node there, the first tick waits for the node's first command as for any other
            self._answered = self._wait_for_node()
        while not rospy().is_shutdown() and not self.stopping:
            if self.opts.duration is not None and self.sim.time_s - t_start >= self.opts.duration:
                break
            stamp = self.sim.time_ns + dt  # a tick's messages carry the tick's end, as recordings do
            while self._jumps and stamp >= self._jumps[0][0] * 1e9:
                _at, back = self._jumps.pop(0)
                self.clock_offset -= int(round(back * 1e9))
                _notice(f"clock set {back:g} s back at sim second {stamp / 1e9:.1f}")
            readings = self.sim.sense()
            self._send(self.sim.sensor_messages(readings, stamp, self.classes))
            self._publish_tf(self.sim.tf_message(self._clock_t(stamp), *self._tf_classes), self.tf_pub)
            self._clock(stamp)
            v, w = self._wait_command(readings)
            il, ir, wheel = self.sim.act(v, w)
            self.sim.after_act(il, ir, wheel)
            self._send(self.sim.motion_messages(il, ir, wheel, w, stamp, self.classes))
            ticks += 1
            if self.opts.realtime is not None:
                lag = wall0 + (self.sim.time_s - t_start) / self.opts.realtime - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
        x, y, _ = self.sim.pose
        return {
            "ticks": ticks,
            "sim_seconds": self.sim.time_s - t_start,
            "wall_s": time.monotonic() - wall0,
            "published": dict(self.published),
            "commands": self.commands,
            "pose": [x, y],
        }

    def _clock_t(self, t_ns: int):
        return genpy().Time(nsecs=max(int(t_ns) + self.clock_offset, 0))

    def close(self) -> None:
        """Stop watching the master, close the recording bag and shut rospy down."""
        self.watch.stop()
        if self._bag is not None:
            self._bag.close()
        rospy().signal_shutdown("spikenav ros sim finished")


def _set_param(uri: str, key: str, value) -> None:
    ros_master.set_param(uri, "/spikenav_sim", key, value)
