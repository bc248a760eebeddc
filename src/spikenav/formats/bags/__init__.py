"""ROS bags (ROS 1 and ROS 2, through rosbags): topic mapping, reading into typed streams, writing, and checking a damaged file.

* :class:`Topics` / :func:`load_topic_map`: which topic carries which stream
  (:mod:`spikenav.formats.bags.topics`);
* :mod:`spikenav.formats.bags.read` (a bag into typed streams), :mod:`spikenav.formats.bags.write`
  (a drive into a bag) and :mod:`spikenav.formats.bags.check` (a damaged file refused in one line).

rosbags is imported only by :mod:`spikenav.formats.bags.rosbags_io`, when a bag is opened (so the
topic mapping needs only the standard library); bag code elsewhere goes through it.
"""

from spikenav.formats.bags.topics import BagError, Topics, load_topic_map

__all__ = ["BagError", "Topics", "load_topic_map"]
