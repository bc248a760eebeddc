"""The learning node's ROS 2 plumbing: :class:`~spikenav.ros.ros1.link.RosLink`'s inbox, clock and
checks over DDS (``cyclonedds``) instead of rospy.

Everything after the transport is the ROS 1 node's: the same inbox of stamped messages, the
same tick and settle logic, the same shared pipeline (:mod:`spikenav.ros.ros1.legs`). What differs:

* topics are DDS topics with ROS 2 names, types and QoS (:mod:`spikenav.ros.ros2.dds`); inputs
  are read best effort (a best-effort reader matches every writer), ``tf_static`` reliable and
  transient local, as tf2 reads it;
* the position comes from the pose source of the topic map: GPS fixes, TF (the chain
  ``map -> ... -> base_link``, :mod:`spikenav.ros.ros2.tf`) or AMCL's pose. Map-frame poses reach
  the pipeline as the ``fix`` stream, placed by :meth:`Ros2Link.locate` (no geographic origin
  needed);
* robot time is ``/clock`` with ``--use-sim-time`` (ROS 2 has no parameter server to ask);
* a topic published with another type is found in DDS discovery (its type name), and a run
  that sees no participant at all says so, naming the domain.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from spikenav.ros.ros1.convert import fix_xy
from spikenav.ros.ros1.link import RosLink, TopicError
from spikenav.ros.ros2 import cyclone, dds, msgs
from spikenav.ros.ros2.tf import MissingTransformError, TfBuffer
from spikenav.ros.ros2.topics import PUBLISHED, Ros2Topics


@dataclass
class MapPose:
    """The robot's pose in the map frame (from TF), as the pipeline's position stream."""

    header: msgs.Header
    x: float
    y: float
    yaw: float


def _profile(role: str) -> str:
    return dds.LATCHED if role == "tf_static" else dds.SENSOR


class Ros2Link(RosLink):
    """Join the DDS domain, read the sensors and the pose source, publish commands, plan and map.

    Parameters
    ----------
    topics : Ros2Topics
    wait_s : float
        Wall seconds to wait for each stream's first message.
    on_event : callable
        One-line notices.
    namespace : str
        ``--namespace``: relative topic names go under it.
    use_sim_time : bool
        Tick on ``/clock``.
    listen_cmd : bool
        Read ``cmd_vel`` too (``--drive goal``: Nav2's commands are the control ticks).
    route_graph : path, optional
        Rewrite this Nav2 Route Server graph (GeoJSON, learned costs) whenever the map is published.
    """

    needs_origin = True
    topics: Ros2Topics

    def __init__(
        self,
        topics: Ros2Topics,
        wait_s: float,
        on_event,
        namespace: str = "",
        use_sim_time: bool = False,
        listen_cmd: bool = False,
        route_graph=None,
    ):
        super().__init__(topics, wait_s, on_event, listen_cmd=listen_cmd)
        self.route_graph = route_graph
        self.namespace = dds.check_namespace(namespace)
        self.sim_time = bool(use_sim_time)
        self.needs_origin = topics.pose_source == "gps"
        self.tf = TfBuffer()
        self._tf_error = None
        self.bus: dds.Bus | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # ------------------------------------------------------------------ start / stop
    def start(self) -> Ros2Link:
        """Create the participant, the readers and writers, and the reading thread.

        Raises
        ------
        DdsError
        """
        t = self.topics
        self.bus = dds.Bus(self.namespace)
        roles = list(t.sensor_roles())
        if self.listen_cmd:
            roles.append("cmd_vel")
        if self.sim_time:
            roles.append("clock")
        self._classes = {r: msgs.TYPES[t.type_of(r)] for r in roles}
        self.readers = {r: self.bus.reader(t.name(r), msgs.TYPES[t.type_of(r)], _profile(r)) for r in roles}
        self.writers = {
            r: self.bus.writer(
                t.name(r), msgs.TYPES[t.type_of(r)], dds.LATCHED if r in ("plan", "learned_map") else dds.DEFAULT
            )
            for r in PUBLISHED
        }
        self._thread = threading.Thread(target=self._read_loop, name="spikenav-ros2-reader", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the robot (errors ignored), end the reader thread and close the bus."""
        try:
            if self.bus is not None:
                self.stop_robot()
        except Exception:  # closing must not hide the error that ended the run
            pass
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self.bus is not None:
            self.bus.close()

    def _started_bus(self) -> dds.Bus:
        """The participant :meth:`start` made (reading, checking types and peers need it)."""
        if self.bus is None:
            raise TopicError("the ROS 2 link is used before start()")
        return self.bus

    # ------------------------------------------------------------------ reading
    def _read_loop(self) -> None:
        ws = cyclone.WaitSet(self._started_bus().dp)
        unread = cyclone.SampleState.NotRead | cyclone.ViewState.Any | cyclone.InstanceState.Any
        for reader in self.readers.values():
            ws.attach(cyclone.ReadCondition(reader, unread))
        while not self._stop.is_set():
            ws.wait(cyclone.duration(milliseconds=100))
            for role, reader in self.readers.items():
                for msg in reader.take(N=256):
                    if isinstance(msg, self._classes[role]):  # not a writer's dispose/unregister notice
                        self._dispatch(role, msg)

    def _dispatch(self, role: str, msg) -> None:
        if role == "clock":
            self._on_clock(msg)
        elif role in ("tf", "tf_static"):
            self._on_tf(msg, role == "tf_static")
        elif role == "amcl_pose":
            self._on_msg(msg, "fix")
        elif role == "cmd_vel" and self.topics.type_of("cmd_vel").endswith("TwistStamped"):
            self._on_msg(msg.twist, "cmd_vel")  # the node reads linear.x and angular.z
        else:
            self._on_msg(msg, role)

    def _sim_time_param(self) -> bool:
        """ROS 2 has no parameter server to ask: ``--use-sim-time`` decides."""
        return self.sim_time

    def _on_clock(self, msg) -> None:
        with self._tick:
            self._clock_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
            self._clock = self._clock_ns / 1e9
            self._tick.notify_all()

    def _on_tf(self, msg, static: bool) -> None:
        f = self.topics.frames
        changed = self.tf.add(msg, static)
        if not self.tf.on_chain(changed, f["map"], f["base"]):
            return
        x, y, yaw, ns = self.tf.pose(f["map"], f["base"])
        self._on_msg(MapPose(msgs.Header(stamp=msgs.stamp(ns), frame_id=f["map"]), x, y, yaw), "fix")

    def locate(self, msg, origin) -> tuple[float, float]:
        """Map-frame (x, y) of a position message: a fix (at the origin), an AMCL pose, a TF pose."""
        if isinstance(msg, MapPose):
            return msg.x, msg.y
        if isinstance(msg, msgs.PoseWithCovarianceStamped):
            p = msg.pose.pose.position
            return (p.x, p.y) if math.isfinite(p.x) and math.isfinite(p.y) else (math.nan, math.nan)
        return fix_xy(msg, origin)

    # ------------------------------------------------------------------ startup checks
    def _resolved(self, role: str) -> str:
        if role == "fix" and self.topics.pose_source != "gps":
            f = self.topics.frames
            if self.topics.pose_source == "tf":
                return f"{dds.resolve(self.topics.name('tf'), self.namespace)} ({f['map']} -> {f['base']})"
            return dds.resolve(self.topics.name("amcl_pose"), self.namespace)
        return dds.resolve(self.topics.name(role), self.namespace)

    def _wrong_types(self, roles) -> str | None:
        published = self._started_bus().published_types()
        for r in roles:
            if r == "fix":
                r = self.topics.position_role()
            if r == "tf" or r not in self.topics.types:  # TF: two topics, checked by the pose's wait
                continue
            want = msgs.dds_name(self.topics.type_of(r))
            other = published.get(dds.dds_topic(self.topics.name(r), self.namespace), set()) - {want}
            if other:
                have = sorted(other)[0]
                return (
                    f"{self._resolved(r)} is published as {_ros_name(have)} (DDS type {have}), but the {r} topic "
                    f"must be {self.topics.type_of(r)}; fix the --topics map"
                )
        return None

    def wait_for_sensors(self, roles) -> None:
        """Wait for ``roles`` and the position (its first fix, pose or complete TF chain).

        Raises
        ------
        TopicError
            Another type on a topic; no participant on the domain; a silent stream; a missing transform.
        """
        try:
            super().wait_for_sensors([*roles, "fix"])
        except TopicError as exc:
            if self._started_bus().peers() == 0:
                raise TopicError(
                    f"no DDS participant found on domain {dds.domain_id()} (ROS_DOMAIN_ID) within "
                    f"{self.wait_s:g} s, so nothing publishes {self._resolved(roles[0])}: is the robot "
                    "up, on this domain, and reachable on this network interface (CYCLONEDDS_URI)?"
                ) from None
            if self.topics.pose_source == "tf" and not self.seen("fix"):
                f = self.topics.frames
                try:
                    self.tf.chain(f["map"], f["base"])
                except MissingTransformError as missing:
                    raise TopicError(str(missing)) from None
            if self.topics.pose_source == "amcl" and not self.seen("fix") and all(self.seen(r) for r in roles):
                raise TopicError(
                    f"no pose on {self._resolved('fix')} ({self.topics.type_of('amcl_pose')}, the "
                    f"amcl_pose topic) within {self.wait_s:g} s; is AMCL running and localised?"
                ) from None
            raise exc from None

    # ------------------------------------------------------------------ publishing
    def command(self, v: float, w: float) -> None:
        """Publish ``cmd_vel`` (m/s forward, rad/s counter-clockwise), stamped if its type is ``TwistStamped``."""
        twist = msgs.Twist(linear=msgs.Vector3(x=float(v)), angular=msgs.Vector3(z=float(w)))
        if self.topics.type_of("cmd_vel").endswith("TwistStamped"):
            header = msgs.Header(stamp=msgs.stamp(self.now_ns()), frame_id=self.topics.frames["base"])
            self.writers["cmd_vel"].write(msgs.TwistStamped(header=header, twist=twist))
        else:
            self.writers["cmd_vel"].write(twist)

    def goal(self, x: float, y: float, stamp: float) -> None:
        """Publish a Nav2 goal (``goal_pose``) at map-frame (x, y)."""
        self.writers["goal"].write(
            msgs.PoseStamped(
                header=msgs.Header(stamp=msgs.stamp(int(max(stamp, 0.0) * 1e9)), frame_id=self.topics.frames["map"]),
                pose=msgs.Pose(position=msgs.Point(x=float(x), y=float(y))),
            )
        )

    def publish(self, role: str, msg) -> None:
        """Publish ``msg`` with the writer of ``role``."""
        self.writers[role].write(msg)

    def publish_plan(self, graph, nodes) -> None:
        """Publish the plan about to be driven as ``nav_msgs/Path`` on ``plan``."""
        from spikenav.ros.ros1.viz import path_msg

        self.publish("plan", path_msg(graph, nodes, msgs.stamp(self.now_ns()), msgs.VIZ_CLASSES))

    def publish_map(self, model) -> None:
        """Publish ``model``'s learned map on ``learned_map`` and rewrite the ``--route-graph`` file, if any."""
        from spikenav.ros.ros1.viz import map_msg

        self.publish("learned_map", map_msg(model, msgs.stamp(self.now_ns()), classes=msgs.VIZ_CLASSES))
        if self.route_graph is not None:  # atomic: a Route Server reloading it never reads half a file
            from spikenav.formats.nav2.geojson import write_geojson

            write_geojson(model, self.route_graph)


def _ros_name(dds_type: str) -> str:
    """``pkg::msg::dds_::Type_`` as ``pkg/msg/Type`` (other names unchanged)."""
    parts = dds_type.split("::")
    if len(parts) == 4 and parts[2] == "dds_" and parts[3].endswith("_"):
        return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"
    return dds_type
