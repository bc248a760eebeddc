"""Every ROS 2 message type the node uses: our CDR bytes equal rosbags' serializer's (Jazzy)."""

from __future__ import annotations

import pytest

from .fill import Counter, fill, same_fields


def _types():
    from spikenav.ros.ros2.msgs import TYPES

    return sorted(TYPES)


@pytest.fixture(scope="module")
def store(cyclone):
    from spikenav.ros.ros2.dds import typestore

    return typestore()


@pytest.mark.parametrize("seq_len", [0, 3])
def test_every_type_serializes_as_rosbags_does(store, seq_len):
    from spikenav.ros.ros2.msgs import TYPES

    checked = 0
    for ros_type in _types():
        theirs = fill(store, ros_type, Counter(len(ros_type)), seq_len)
        raw = bytes(store.serialize_cdr(theirs, ros_type))
        ours = TYPES[ros_type].deserialize(raw)
        assert same_fields(theirs, ours) == [], ros_type
        assert bytes(ours.serialize()) == raw, ros_type
        assert store.deserialize_cdr(bytes(ours.serialize()), ros_type) is not None
        checked += 1
    assert checked == len(TYPES) >= 30


def test_defaults_are_ros2_defaults(store):
    """A default-made message is the bytes of rosbags' all-defaults message (Quaternion w = 1)."""
    from spikenav.ros.ros2.msgs import TYPES

    q = store.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    assert bytes(TYPES["geometry_msgs/msg/Quaternion"]().serialize()) == bytes(
        store.serialize_cdr(q, "geometry_msgs/msg/Quaternion")
    )


def test_dds_type_names_follow_ros2(cyclone):
    from spikenav.ros.ros2.msgs import TYPES, dds_name

    assert dds_name("sensor_msgs/msg/NavSatFix") == "sensor_msgs::msg::dds_::NavSatFix_"
    for ros_type, cls in TYPES.items():
        assert cls.__idl_typename__ == dds_name(ros_type)
