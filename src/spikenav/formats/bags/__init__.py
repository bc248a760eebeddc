"""ROS bags (ROS 1 and ROS 2, through rosbags): topic mapping, reading into typed streams, writing, and checking a damaged file."""
