"""spikenav on ROS 2 over DDS (Cyclone DDS), without rclpy: messages, topics, tf, the node and the simulated park.

Modules
-------
env
    Is the DDS binding importable here (and how to install it when not).
topics
    The ROS 2 topic map (names, types, the pose source and frames) from a TOML file.
cyclone
    The one module that imports the Cyclone DDS binding (``cyclonedds``).
msgs, dds, tf
    The ROS 2 messages as IDL structs, the DDS participant, a TF buffer.
link, node
    ``spikenav ros2 run``: the ROS 1 node's loop over DDS.
sim
    ``spikenav ros2 sim``: the park publishing a Jackal's topics on DDS.

The package exports only what needs no DDS binding; :mod:`.node` and :mod:`.sim` import
Cyclone DDS (through :mod:`.cyclone`), so a machine without it still gets :func:`require_ros2`'s one-line message.
"""

from spikenav.ros.ros2.env import require_ros2
from spikenav.ros.ros2.topics import Ros2Topics, load_ros2_topics

__all__ = ["Ros2Topics", "load_ros2_topics", "require_ros2"]
