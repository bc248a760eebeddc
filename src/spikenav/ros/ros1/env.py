"""Is ROS 1 importable, and how to get it when not.

ROS 1 comes from Debian 12 packages (``make ros`` installs them as root and appends the
system's ``dist-packages`` to the virtual environment with a ``.pth`` file). Everything in
:mod:`spikenav.ros.ros1` calls :func:`require_ros` before touching rospy, so a machine without ROS
gets one line naming the fix instead of an ImportError.
"""

from __future__ import annotations

import importlib

from spikenav.core.errors import SpikenavError

#: Debian packages that provide what spikenav's ROS node imports (``make ros`` installs them).
DEBIAN_PACKAGES = (
    "ros-core",
    "python3-rospy",
    "python3-rosbag",
    "python3-genpy",
    "python3-std-msgs",
    "python3-sensor-msgs",
    "python3-nav-msgs",
    "python3-geometry-msgs",
    "python3-visualization-msgs",
    "python3-rosgraph-msgs",
)

#: Modules that must import for the node to run.
REQUIRED_MODULES = (
    "rospy",
    "rosgraph",
    "genpy",
    "std_msgs.msg",
    "sensor_msgs.msg",
    "nav_msgs.msg",
    "geometry_msgs.msg",
    "visualization_msgs.msg",
    "rosgraph_msgs.msg",
)

INSTALL_HINT = (
    "ROS 1 is not installed: run `make ros` as root (apt-get install "
    + " ".join(DEBIAN_PACKAGES)
    + ", then a .pth file adding /usr/lib/python3/dist-packages to the venv)"
)


class RosUnavailableError(SpikenavError):
    """ROS 1 (rospy and the message packages) cannot be imported here."""


def missing_module() -> str | None:
    """The first ROS module that does not import, or None when all do."""
    for name in REQUIRED_MODULES:
        try:
            importlib.import_module(name)
        except Exception:  # ImportError, or a broken install raising something else
            return name
    return None


def ros_available() -> bool:
    """True when rospy and the message packages import."""
    return missing_module() is None


def require_ros() -> None:
    """Raise :class:`RosUnavailableError` (one line with the install command) without ROS 1.

    Raises
    ------
    RosUnavailableError
        A required module is missing.

    Examples
    --------
    Skipped here: it raises on a machine without ROS 1.

    >>> from spikenav.ros.ros1 import require_ros
    >>> require_ros()  # doctest: +SKIP
    """
    name = missing_module()
    if name is not None:
        raise RosUnavailableError(f"{INSTALL_HINT}; `import {name}` failed")
