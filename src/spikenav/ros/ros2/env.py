"""Is ROS 2 over DDS usable here (the ``cyclonedds`` binding and ``rosbags``), and how to get it."""

from __future__ import annotations

import importlib.util

from spikenav.core.errors import SpikenavError

INSTALL_HINT = (
    "ROS 2 over DDS needs the Python packages cyclonedds and rosbags: `make ros2`, or `pip install 'spikenav[ros2]'`"
)


class Ros2UnavailableError(SpikenavError):
    """The cyclonedds binding (or rosbags, for type hashes) cannot be imported."""


def require_ros2() -> None:
    """Raise :class:`Ros2UnavailableError` (one line with the install command) without them.

    Raises
    ------
    Ros2UnavailableError

    Examples
    --------
    Skipped here: it raises on a machine without Cyclone DDS.

    >>> from spikenav.ros.ros2 import require_ros2
    >>> require_ros2()  # doctest: +SKIP
    """
    for name in ("cyclonedds", "rosbags"):
        if importlib.util.find_spec(name) is None:
            raise Ros2UnavailableError(f"{INSTALL_HINT}; `import {name}` failed")
    try:
        import spikenav.ros.ros2.cyclone  # noqa: F401  (loads the binding and its bundled C library)
    except Exception as exc:  # a wheel without its C library raises here
        raise Ros2UnavailableError(f"{INSTALL_HINT}; the cyclonedds C library does not load ({exc})") from None
