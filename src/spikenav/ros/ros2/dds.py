"""ROS 2 on DDS without rclpy: names, QoS, type hashes and one participant (``cyclonedds``).

ROS 2's mapping onto DDS (the design article "Topic and Service name mapping to DDS" and
the RMWs' sources, summarised in ``docs/ros2.md``):

* a topic ``/ns/name`` is the DDS topic ``rt/ns/name``; a relative name is put under the
  node's namespace (``--namespace``);
* ``pkg/msg/Type`` is the DDS type ``pkg::msg::dds_::Type_`` (:mod:`spikenav.ros.ros2.msgs`);
* QoS profiles: sensor data best effort and volatile (``SensorDataQoS``, depth 5);
  ``/tf_static`` and ``/map`` reliable and transient local (depth 1); the rest reliable
  and volatile, depth 10;
* every writer and reader carries ``typehash=RIHS01_<hex>;`` in its USER_DATA (REP 2016,
  the hash of REP 2011, computed by ``rosbags``), as Jazzy's RMWs expect;
* the domain is ``ROS_DOMAIN_ID`` (0 when unset).
"""

from __future__ import annotations

import functools
import os
from typing import TYPE_CHECKING

from spikenav.core.errors import SpikenavError
from spikenav.formats.bags import rosbags_io

if TYPE_CHECKING:  # cyclonedds (through ros2.cyclone) is imported where a participant is made
    from spikenav.ros.ros2.cyclone import BuiltinDataReader, Topic

SENSOR, DEFAULT, LATCHED = "sensor", "default", "latched"
#: ROS 2's largest usable domain id on Linux (the RTPS port formula runs out above it).
MAX_DOMAIN_ID = 232

#: Clearpath's Jazzy motor feedback (clearpath_msgs, branch jazzy; see docs/ros2.md), for the type hash.
CLEARPATH_MSGS = {
    "clearpath_platform_msgs/msg/DriveFeedback": "float32 current\nfloat32 duty_cycle\nfloat32 bridge_temperature\n"
    "float32 motor_temperature\nfloat32 measured_velocity\nfloat32 measured_travel\nbool driver_fault\n",
    "clearpath_platform_msgs/msg/Feedback": "std_msgs/Header header\nDriveFeedback[2] drivers\nint8 commanded_mode\n"
    "int8 actual_mode\n",
}


class DdsError(SpikenavError):
    """DDS cannot be used: no network interface, a bad domain id, a broken CYCLONEDDS_URI."""


class NameError_(SpikenavError, ValueError):
    """A ROS 2 topic name or namespace that cannot be used."""


def domain_id() -> int:
    """``ROS_DOMAIN_ID`` (0 when unset).

    Raises
    ------
    DdsError
        Not an integer in 0..232.
    """
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise DdsError(f"ROS_DOMAIN_ID={text!r} is not a domain id (an integer from 0 to {MAX_DOMAIN_ID})")
    return value


def check_namespace(ns: str | None) -> str:
    """A namespace as ``/a/b`` ('' for none).

    Raises
    ------
    NameError_
    """
    ns = (ns or "").strip()
    if ns in ("", "/"):
        return ""
    parts = [p for p in ns.strip("/").split("/")]
    if not all(p and (p[0].isalpha() or p[0] == "_") and all(c.isalnum() or c == "_" for c in p) for p in parts):
        raise NameError_(
            f"namespace {ns!r} is not a ROS 2 namespace (letters, digits and _ between /, "
            "each part starting with a letter or _)"
        )
    return "/" + "/".join(parts)


def resolve(name: str, namespace: str = "") -> str:
    """The fully qualified ROS 2 name of ``name`` under ``namespace`` (``/ns/name``)."""
    if name.startswith("/"):
        return "/" + name.strip("/")
    return f"{namespace}/{name.strip('/')}"


def dds_topic(name: str, namespace: str = "") -> str:
    """The DDS topic of a ROS 2 topic (``rt/ns/name``)."""
    return "rt" + resolve(name, namespace)


def profile_of(name: str) -> str:
    """ROS 2's QoS profile for a fully qualified topic name (see the module notes)."""
    base = name.rsplit("/", 1)[-1]
    if base in ("tf_static", "map"):
        return LATCHED
    return DEFAULT


@functools.cache
def _typestore():
    return rosbags_io.typestore("jazzy", CLEARPATH_MSGS)


@functools.cache
def type_hash(ros_type: str) -> str:
    """REP 2011's ``RIHS01_<64 hex>`` of a ROS 2 type (``pkg/msg/Type``)."""
    return _typestore().hash_rihs01(ros_type)


def typestore():
    """``rosbags``' Jazzy type store with Clearpath's motor feedback registered."""
    return _typestore()


def qos(profile: str, ros_type: str):
    """The cyclonedds ``Qos`` of a ROS 2 profile, plain CDR, with the type hash in USER_DATA."""
    from spikenav.ros.ros2.cyclone import Policy, Qos

    reliability = Policy.Reliability.BestEffort if profile == SENSOR else Policy.Reliability.Reliable(1_000_000_000)
    durability = Policy.Durability.TransientLocal if profile == LATCHED else Policy.Durability.Volatile
    depth = {SENSOR: 5, DEFAULT: 10, LATCHED: 1}[profile]
    return Qos(
        reliability,
        durability,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
        Policy.Userdata(f"typehash={type_hash(ros_type)};".encode()),
    )


def participant():
    """A DDS participant on ``ROS_DOMAIN_ID``.

    Raises
    ------
    DdsError
        Cyclone DDS could not start: no usable network interface, or a broken ``CYCLONEDDS_URI``.
    """
    from spikenav.ros.ros2.cyclone import DDSException, DomainParticipant

    dom = domain_id()
    try:
        return DomainParticipant(dom)
    except DDSException as exc:
        uri = os.environ.get("CYCLONEDDS_URI")
        where = f" with CYCLONEDDS_URI={uri[:80]!r}" if uri else ""
        raise DdsError(
            f"cannot start DDS on domain {dom}{where}: no usable network interface or a bad "
            f"configuration ({str(exc).strip()[:120]}); check `ip addr` and CYCLONEDDS_URI"
        ) from None


def loopback_uri() -> str:
    """A ``CYCLONEDDS_URI`` keeping DDS on 127.0.0.1 (tests; one machine): no multicast, a
    unicast peer list on loopback.
    """
    return (
        '<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/>'
        "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"
        '<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
    )


class Bus:
    """One participant with ROS 2 named writers and readers.

    Parameters
    ----------
    namespace : str
        Put relative topic names under it.
    """

    def __init__(self, namespace: str = ""):
        self.namespace = check_namespace(namespace)
        self.dp = participant()
        self._topics: dict[str, tuple[Topic, str]] = {}  # DDS name -> (topic, ROS type)
        self._pubs: BuiltinDataReader | None = None

    def _topic(self, name: str, cls, q):
        from spikenav.ros.ros2.cyclone import Topic
        from spikenav.ros.ros2.msgs import ros_type

        dds = dds_topic(name, self.namespace)
        have = self._topics.get(dds)
        if have is None:
            have = self._topics[dds] = (Topic(self.dp, dds, cls, qos=q), ros_type(cls))
        elif have[1] != ros_type(cls):
            raise SpikenavError(f"{resolve(name, self.namespace)} is used as {have[1]} and as {ros_type(cls)}")
        return have[0]

    def writer(self, name: str, cls, profile: str | None = None):
        """A DDS writer of ``cls`` on ROS topic ``name`` in the bus's namespace, with its QoS profile."""
        from spikenav.ros.ros2.cyclone import DataWriter
        from spikenav.ros.ros2.msgs import ros_type

        q = qos(profile or profile_of(resolve(name, self.namespace)), ros_type(cls))
        return DataWriter(self.dp, self._topic(name, cls, q), qos=q)

    def reader(self, name: str, cls, profile: str | None = None):
        """A DDS reader of ``cls`` on ROS topic ``name`` in the bus's namespace, with its QoS profile."""
        from spikenav.ros.ros2.cyclone import DataReader
        from spikenav.ros.ros2.msgs import ros_type

        q = qos(profile or profile_of(resolve(name, self.namespace)), ros_type(cls))
        return DataReader(self.dp, self._topic(name, cls, q), qos=q)

    def published_types(self) -> dict[str, set[str]]:
        """DDS topic -> the type names other participants publish it with (discovery data)."""
        from spikenav.ros.ros2.cyclone import BuiltinDataReader, BuiltinTopicDcpsPublication

        if self._pubs is None:
            self._pubs = BuiltinDataReader(self.dp, BuiltinTopicDcpsPublication)
        out: dict[str, set[str]] = {}
        for s in self._pubs.read(N=1000):
            if s.participant_key != self.dp.guid:
                out.setdefault(s.topic_name, set()).add(s.type_name)
        return out

    def peers(self) -> int:
        """Other participants discovered on the domain."""
        from spikenav.ros.ros2.cyclone import BuiltinDataReader, BuiltinTopicDcpsParticipant

        if not hasattr(self, "_parts"):
            self._parts = BuiltinDataReader(self.dp, BuiltinTopicDcpsParticipant)
        return len({s.key for s in self._parts.read(N=1000)} - {self.dp.guid})

    def close(self) -> None:
        """Drop the topics and the participant."""
        self._topics.clear()
        self.dp = None
