"""spikenav on ROS 1: the paper's learning loop as a rospy node, and the simulated park as one.

Modules
-------
env
    Is ROS 1 importable here (and how to install it when not).
rospy_lib
    The one module that imports rospy, genpy, rosbag and the message packages (on first use).
master
    The ROS master: reachability with a timeout, starting one, watching it restart.
topics
    The topic map (names and types) from a TOML file; defaults are the authors' Jackal.
jackal
    ``jackal_msgs/Feedback`` and ``DriveFeedback`` generated at run time with genpy.
sim
    ``spikenav ros sim``: the park and its robot publishing the Jackal's topics on sim time.
node
    ``spikenav ros run``: Levy goal, SWP plan, drive, measure, E-prop, over real topics.

Nothing here imports rospy at import time: the modules reach it through :mod:`.rospy_lib` when
they talk to ROS, after :func:`spikenav.ros.ros1.env.require_ros` has checked it is there (one
line saying how to install ROS 1 when it is missing).
"""

from spikenav.ros.ros1.env import require_ros
from spikenav.ros.ros1.node import NodeOptions, run_ros_node
from spikenav.ros.ros1.sim import SimOptions, run_sim_node
from spikenav.ros.ros1.topics import TopicMap, load_topics

__all__ = ["NodeOptions", "SimOptions", "TopicMap", "load_topics", "require_ros", "run_ros_node", "run_sim_node"]
