"""The learning node's rospy plumbing: one ordered inbox of sensor messages, publishers, time.

Every sensor message is appended, with its stamp, to one inbox in the order rospy delivers
it; the node drains the inbox once per control tick and hands the messages to the live
pipeline (:mod:`spikenav.ros.ros1.pipeline`), which orders them as a replay would.

Time. With ``/use_sim_time`` the node ticks on ``/clock`` (10 Hz of robot time, however fast
the simulator runs); without it, on the wall clock. A clock that moves backwards is reported
once per jump and the tick counter follows it; legs count only forward time (see
:mod:`spikenav.ros.ros1.node`).
"""

from __future__ import annotations

import threading
import time
import xmlrpc.client

from spikenav.core.errors import SpikenavError
from spikenav.ros.ros1 import convert
from spikenav.ros.ros1 import master as ros_master
from spikenav.ros.ros1.jackal import classes as jackal_classes
from spikenav.ros.ros1.rospy_lib import msg_class, rospy, time_from_sec
from spikenav.ros.ros1.schedule import StreamSchedule
from spikenav.ros.ros1.topics import SENSOR_ROLES, RobotTopics

NODE_NAME = "spikenav"


class TopicError(SpikenavError):
    """A configured topic never publishes, or publishes another message type."""


class ClockStoppedError(SpikenavError):
    """The robot's clock (``/clock``) stopped advancing."""


def message_classes() -> dict[str, type]:
    """Message class per role (rospy)."""
    feedback, drive_feedback = jackal_classes()
    return {
        "scan": msg_class("sensor_msgs/LaserScan"),
        "feedback": feedback,
        "drive_feedback": drive_feedback,
        "imu": msg_class("sensor_msgs/Imu"),
        "fix": msg_class("sensor_msgs/NavSatFix"),
        "fix_accuracy": msg_class("std_msgs/Float32"),
        "odometry": msg_class("nav_msgs/Odometry"),
        "initialpose": msg_class("geometry_msgs/PoseWithCovarianceStamped"),
        "cmd_vel": msg_class("geometry_msgs/Twist"),
        "goal": msg_class("geometry_msgs/PoseStamped"),
        "plan": msg_class("nav_msgs/Path"),
        "learned_map": msg_class("visualization_msgs/MarkerArray"),
    }


#: Sensor stamps this far (s) from the node's clock are on another clock (sim time read as wall, or back).
CLOCK_MISMATCH_S = 86_400.0
#: Wall seconds :meth:`RosLink.settle` waits for a message that is due (``--settle``), and at
#: most for one only guessed due (a stream whose schedule is not known yet).
SETTLE_S = 1.0


def stamp_of(msg, fallback_ns: int) -> int:
    """Integer nanoseconds of a message's ``header.stamp`` (``fallback_ns`` for messages without a header)."""
    h = getattr(msg, "header", None)
    return convert.stamp_ns(h.stamp) if h is not None else int(fallback_ns)


class RosLink:
    """Connect to the master, subscribe the sensors, publish commands, path and map.

    Parameters
    ----------
    topics : RobotTopics
    wait_s : float
        Wall seconds to wait for the master and for each sensor's first message.
    on_event : callable
        Receives one-line notices (master lost / back, clock jumps).
    """

    def __init__(
        self, topics: RobotTopics, wait_s: float, on_event, listen_cmd: bool = False, node_name: str = NODE_NAME
    ):
        self.topics, self.wait_s, self.on_event = topics, float(wait_s), on_event
        self.listen_cmd, self.node_name = listen_cmd, node_name
        self._lock = threading.Lock()
        self._tick = threading.Condition(self._lock)
        self._inbox: list[tuple[str, float, object]] = []
        self._seen: dict[str, int] = {}
        self.schedule = StreamSchedule()
        self.settle_s = SETTLE_S
        self._clock: float | None = None
        self._clock_ns = 0
        self.watch: ros_master.MasterWatch | None = None
        self.sim_time = False
        self._uri: str | None = None

    # ------------------------------------------------------------------ start / stop
    def start(self) -> RosLink:
        """Check the master (one line naming the URI when absent), init the node, subscribe.

        Raises
        ------
        MasterUnreachableError, TopicError
        """
        uri = self._uri = ros_master.master_uri()
        ros_master.wait_for_master(uri, self.wait_s)
        self.sim_time = bool(ros_master.get_param(uri, "/" + NODE_NAME, "/use_sim_time", False))
        rospy().init_node(self.node_name, disable_signals=True, disable_rosout=True)
        classes = message_classes()
        self.classes = classes
        self._subs = [
            rospy().Subscriber(
                self.topics.name(role),
                classes[role],
                self._on_msg,
                callback_args=role,
                queue_size=1000,
                tcp_nodelay=True,
            )
            for role in SENSOR_ROLES
        ]
        if self.listen_cmd:  # move_base drives: its cmd_vel are the control ticks
            self._subs.append(
                rospy().Subscriber(
                    self.topics.name("cmd_vel"),
                    classes["cmd_vel"],
                    self._on_msg,
                    callback_args="cmd_vel",
                    queue_size=1000,
                    tcp_nodelay=True,
                )
            )
        # always: a simulator started with the node may set /use_sim_time only after this start
        clock = msg_class("rosgraph_msgs/Clock")
        self._subs.append(rospy().Subscriber("/clock", clock, self._on_clock, queue_size=100, tcp_nodelay=True))
        self.pub = {
            role: rospy().Publisher(
                self.topics.name(role),
                classes[role],
                queue_size=10,
                latch=role in ("plan", "learned_map"),
                tcp_nodelay=True,
            )
            for role in ("cmd_vel", "goal", "plan", "learned_map")
        }
        self.watch = ros_master.MasterWatch(uri, self.on_event)
        self.watch.start()
        return self

    def close(self) -> None:
        """Stop the robot, close the input bag, leave the master."""
        try:
            self.stop_robot()
        except Exception:
            pass
        if self.watch is not None:
            self.watch.stop()
        rospy().signal_shutdown("spikenav ros run finished")

    # ------------------------------------------------------------------ callbacks
    def _on_msg(self, msg, role: str) -> None:
        with self._lock:
            stamp = stamp_of(msg, self._now_ns_locked())
            self._inbox.append((role, stamp, msg))
            self._seen[role] = self._seen.get(role, 0) + 1
            if not hasattr(msg, "header"):  # stamped on arrival: no schedule to wait for
                return
            self.schedule.heard(role, stamp)
            self._tick.notify_all()

    def _on_clock(self, msg) -> None:
        with self._tick:
            self._clock_ns = int(msg.clock.to_nsec())
            self._clock = self._clock_ns / 1e9
            self._tick.notify_all()

    def _now_ns_locked(self) -> int:
        if self.sim_time:
            return self._clock_ns if self._clock is not None else 0
        return time.time_ns()

    def now_ns(self) -> int:
        """Robot time in integer nanoseconds."""
        with self._lock:
            return self._now_ns_locked()

    def _now_locked(self) -> float:
        if self.sim_time:
            return self._clock if self._clock is not None else 0.0
        return time.time()

    # ------------------------------------------------------------------ startup checks
    def wait_for_sensors(self, roles) -> None:
        """Wait for the robot's clock and the first message of each of ``roles``.

        A simulator started together with the node may set ``/use_sim_time`` after the node
        came up: the parameter is read again while waiting, and once it is set the node runs
        on ``/clock`` (never on the wall clock read as robot time).

        Raises
        ------
        TopicError
            A topic is published with another message type, never delivers within ``wait_s``,
            ``/clock`` never publishes under sim time, or the sensors' stamps are on another
            clock than the node's (days apart).
        """
        deadline = time.monotonic() + self.wait_s
        next_param = 0.0
        while True:
            if not self.sim_time and time.monotonic() >= next_param:
                next_param = time.monotonic() + 0.25
                if self._sim_time_param():
                    self._switch_to_sim_time()
            with self._lock:
                missing = [r for r in roles if not self._seen.get(r)]
                clock_ok = not self.sim_time or self._clock is not None
            if not missing and clock_ok:
                self._check_clock_agrees(roles)
                if self.sim_time:  # /clock may come after the messages it stamps: let it catch up
                    self.wait_until(max(self.schedule.newest.get(r, 0) for r in roles) / 1e9, self.now())
                return
            wrong = self._wrong_types([r for r in SENSOR_ROLES if r != "initialpose"])
            if wrong:
                raise TopicError(wrong)
            if time.monotonic() >= deadline:
                if not clock_ok:
                    raise TopicError(
                        f"/use_sim_time is set but /clock never published within {self.wait_s:g} s; "
                        "start the simulator or unset /use_sim_time"
                    )
                silent = ", ".join(f"{self._resolved(r)} ({self.topics.type_of(r)}, the {r} topic)" for r in missing)
                raise TopicError(  # every silent topic in the one line: a slow sensor must not hide a wrong name
                    f"no message on {silent} within {self.wait_s:g} s; check the robot's drivers or the --topics map"
                )
            time.sleep(0.05)

    def _sim_time_param(self) -> bool:
        """Whether the master's ``/use_sim_time`` is set now (a transport without one overrides this)."""
        if self._uri is None:  # not started: no master asked yet
            return False
        return bool(ros_master.get_param(self._uri, "/" + NODE_NAME, "/use_sim_time", False))

    def _switch_to_sim_time(self) -> None:
        """``/use_sim_time`` appeared: robot time is ``/clock``; stamps taken on the wall clock are dropped."""
        with self._lock:
            self.sim_time = True
            self._inbox = [m for m in self._inbox if hasattr(m[2], "header")]
        self.on_event("/use_sim_time is set: the robot's time is /clock")

    def _check_clock_agrees(self, roles) -> None:
        with self._lock:
            now = self._now_ns_locked()
            newest = {r: self.schedule.newest[r] for r in roles if r in self.schedule.newest}
        for r, t in newest.items():
            if abs(t - now) > CLOCK_MISMATCH_S * 1e9:
                clock = "/clock" if self.sim_time else "the wall clock (/use_sim_time is not set)"
                raise TopicError(
                    f"{self._resolved(r)} is stamped {(t - now) / 1e9:+.0f} s from the node's time, "
                    f"{clock}; set /use_sim_time as the robot's clock needs"
                )

    def _resolved(self, role: str) -> str:
        return rospy().resolve_name(self.topics.name(role))

    def _wrong_types(self, roles) -> str | None:
        try:
            proxy = ros_master.master_proxy(ros_master.master_uri(), 1.0)
            code, _m, published = ros_master.rpc_reply(proxy.getPublishedTopics("/" + self.node_name, ""))
        except (OSError, xmlrpc.client.Error, ValueError):
            return None
        if code != 1:
            return None
        by_name = dict(published)
        for r in roles:
            name = self._resolved(r)
            if name in by_name and by_name[name] != self.topics.type_of(r):
                return (
                    f"{name} is published as {by_name[name]}, but the {r} topic must be "
                    f"{self.topics.type_of(r)}; fix the --topics map"
                )
        return None

    # ------------------------------------------------------------------ per tick
    def now(self) -> float:
        """Robot time in seconds (``/clock`` under sim time)."""
        with self._lock:
            return self._now_locked()

    def wait_until(self, t: float, last: float) -> float:
        """Block until robot time reaches ``t``, or moves back before ``last``; the time then.

        Raises
        ------
        ClockStoppedError
            The clock did not move for ``wait_s`` wall seconds.
        """
        if not self.sim_time:
            now = time.time()
            if t > now:
                time.sleep(t - now)
            return time.time()
        deadline = time.monotonic() + self.wait_s
        with self._tick:
            while True:
                c = self._clock
                if c is not None and (c >= t - 1e-9 or c < last - 1e-9):
                    return c
                left = deadline - time.monotonic()
                if left <= 0:
                    raise ClockStoppedError(
                        f"/clock stopped at {c:.1f} s for {self.wait_s:g} s (wall); "
                        "is the robot or simulator still running?"
                    )
                self._tick.wait(min(left, 0.5))

    def settle(self, stamp: float, tick_s: float) -> None:
        """Wait up to ``settle_s`` wall seconds for every message due by robot time ``stamp``.

        Messages of one tick travel on separate connections, so the clock may arrive before them.
        When a stream's next message is due is read from its stamps by
        :class:`~spikenav.ros.ros1.schedule.StreamSchedule` (``tick_s``: the control tick); one only
        guessed due is waited for at most :data:`SETTLE_S`. A stream whose known schedule runs out
        is read as silent (one notice) until it publishes: a dead sensor costs one wait. A late
        message read so changes the leg's readings; a loaded machine may need a longer
        ``--settle``. No wait on a wall clock.
        """
        if not self.sim_time:
            return
        due_ns, tick_ns = int(round(stamp * 1e9)) + 1000, int(round(tick_s * 1e9))
        start, widened = time.monotonic(), False
        with self._tick:
            while True:
                known, guessed = self.schedule.due(due_ns, tick_ns)
                waited = time.monotonic() - start
                if guessed and not widened and waited >= min(self.settle_s, SETTLE_S):
                    self.schedule.widen(guessed)
                    widened = True
                if waited >= self.settle_s:
                    self.schedule.silent.update(known)
                    break
                if not known and (widened or not guessed):
                    break
                self._tick.wait(0.05)
        if known:
            self.on_event(
                f"no {', '.join(sorted(known))} message due by {stamp:.2f} s came within {self.settle_s:g} s "
                "(wall); read as silent until it publishes (--settle waits longer)"
            )

    def drain(self) -> list[tuple[str, float, object]]:
        """Every sensor message received since the last drain, in arrival order."""
        with self._lock:
            out, self._inbox = self._inbox, []
        return out

    def seen(self, role: str) -> int:
        """How many messages of ``role`` the link has received so far."""
        with self._lock:
            return self._seen.get(role, 0)

    # ------------------------------------------------------------------ publishing
    def command(self, v: float, w: float) -> None:
        """Publish ``cmd_vel`` (m/s forward, rad/s counter-clockwise)."""
        msg = msg_class("geometry_msgs/Twist")()
        msg.linear.x, msg.angular.z = float(v), float(w)
        self.pub["cmd_vel"].publish(msg)

    def stop_robot(self) -> None:
        """Publish a zero ``cmd_vel``."""
        self.command(0.0, 0.0)

    def goal(self, x: float, y: float, stamp: float) -> None:
        """Publish a move_base goal at local (x, y) metres in frame ``map``."""
        msg = msg_class("geometry_msgs/PoseStamped")()
        msg.header.stamp = time_from_sec(stamp)
        msg.header.frame_id = "map"
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        msg.pose.orientation.w = 1.0
        self.pub["goal"].publish(msg)

    def publish(self, role: str, msg) -> None:
        """Publish ``msg`` on the topic of ``role``."""
        self.pub[role].publish(msg)

    def publish_plan(self, graph, nodes) -> None:
        """The plan about to be driven as ``nav_msgs/Path`` (frame ``map``)."""
        from spikenav.ros.ros1.viz import path_msg

        self.publish("plan", path_msg(graph, nodes, time_from_sec(self.now())))

    def publish_map(self, model) -> None:
        """The learned layers as a ``MarkerArray`` (latched)."""
        from spikenav.ros.ros1.viz import map_msg

        self.publish("learned_map", map_msg(model, time_from_sec(self.now())))
