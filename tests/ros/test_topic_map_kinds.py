"""The two middlewares' topic maps and the ROS API replies, checked where they meet (no ROS needed).

Both links take a topic map through one protocol (``RobotTopics``); the ROS 2 node needs the ROS 2
map (pose source, frames, per-role types), so a ROS 1 map handed to it is refused with one line
before any DDS participant is made, instead of an AttributeError deep in the link.
"""

from __future__ import annotations

import pytest

from spikenav.ros.ros1.master import rpc_reply
from spikenav.ros.ros1.node import NodeOptions
from spikenav.ros.ros1.topics import TopicConfigError, load_topics
from spikenav.ros.ros2.topics import load_ros2_topics

pytest.importorskip("cyclonedds", reason="the ROS 2 node's module needs cyclonedds: pip install 'spikenav[ros2]'")

from spikenav.ros.ros2.node import Ros2NodeOptions, run_ros2_node  # after the skip


def test_the_ros2_node_refuses_a_ros1_topic_map(tmp_path):
    opts = Ros2NodeOptions(
        NodeOptions(model=str(tmp_path / "m.npz"), out=str(tmp_path / "run"), topics=load_topics(None), trials=1)
    )
    with pytest.raises(TopicConfigError, match="needs a ROS 2 topic map.*got TopicMap"):
        run_ros2_node(opts)
    assert not (tmp_path / "run").exists()  # refused before anything was written


def test_both_topic_maps_answer_what_the_node_reads():
    for topics in (load_topics(None), load_ros2_topics(None)):
        assert isinstance(topics.name("imu"), str) and topics.type_of("imu").startswith("sensor_msgs/")
        assert topics.robot_config().dt_s > 0
        assert isinstance(topics.to_dict(), dict) and topics.imu_upside_down is False


def test_a_ros_api_reply_is_a_triple_or_refused():
    assert rpc_reply([1, "ok", 4242]) == (1, "ok", 4242)
    assert rpc_reply((1, "ok", ["/a", "/b"]))[2] == ["/a", "/b"]
    for bad in (None, 7, "abc", [1, "ok"], [1, 2, 3, 4], {"code": 1}):
        with pytest.raises(ValueError, match="not a ROS API reply"):
            rpc_reply(bad)
