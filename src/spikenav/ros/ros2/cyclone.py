"""Cyclone DDS's Python binding (``cyclonedds``): imported here, and only here.

``cyclonedds`` comes with the optional ``ros2`` extra and loads its C library when imported,
so only ROS 2 code paths load it, and all of them through this module: the message structs
(:mod:`spikenav.ros.ros2.msgs`), the participant with its readers and writers
(:mod:`spikenav.ros.ros2.dds`, which imports this module inside the functions that need it),
the node's wait set (:mod:`spikenav.ros.ros2.link`) and the check that the binding loads
(:func:`spikenav.ros.ros2.env.require_ros2`).
"""

from __future__ import annotations

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsParticipant, BuiltinTopicDcpsPublication
from cyclonedds.core import DDSException, InstanceState, Policy, Qos, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as idl_types
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

__all__ = [
    "BuiltinDataReader",
    "BuiltinTopicDcpsParticipant",
    "BuiltinTopicDcpsPublication",
    "DDSException",
    "DataReader",
    "DataWriter",
    "DomainParticipant",
    "IdlStruct",
    "InstanceState",
    "Policy",
    "Qos",
    "ReadCondition",
    "SampleState",
    "Topic",
    "ViewState",
    "WaitSet",
    "duration",
    "idl_types",
]
