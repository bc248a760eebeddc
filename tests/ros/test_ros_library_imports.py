"""ROS 1's libraries and Cyclone DDS are each imported in one module, and only when used.

``rospy``, ``genpy`` and ``rosbag`` come from a ROS 1 install, ``cyclonedds`` from the ``ros2``
extra: :mod:`spikenav.ros.ros1.rospy_lib` and :mod:`spikenav.ros.ros2.cyclone` import them, and
the rest of the tree goes through those two, so the CLI and the ROS packages import without them.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = SRC / "spikenav"

#: library -> the one module that imports it
ONE_PLACE = {
    "rospy": "ros/ros1/rospy_lib.py",
    "genpy": "ros/ros1/rospy_lib.py",
    "rosbag": "ros/ros1/rospy_lib.py",
    "cyclonedds": "ros/ros2/cyclone.py",
}
#: ROS 1 message packages: reached by name through rospy_lib.msg_class, never imported by a statement
MESSAGE_PACKAGES = (
    "geometry_msgs",
    "sensor_msgs",
    "nav_msgs",
    "std_msgs",
    "visualization_msgs",
    "rosgraph_msgs",
    "tf2_msgs",
)


def _importers(library: str) -> list[str]:
    statement = re.compile(rf"^\s*(import {library}(\.|\s|$)|from {library}(\.| import))", re.M)
    return sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if statement.search(p.read_text()))


@pytest.mark.parametrize("library", sorted(ONE_PLACE))
def test_each_library_is_imported_in_its_one_module(library):
    assert _importers(library) == [ONE_PLACE[library]]


@pytest.mark.parametrize("package", MESSAGE_PACKAGES)
def test_message_packages_are_not_imported_by_statement(package):
    assert _importers(package) == []


def test_the_cli_and_the_ros_packages_import_without_loading_them():
    code = (
        "import sys\n"
        "from spikenav.cli.main import build_parser\n"
        "build_parser()\n"
        "import spikenav.ros.ros1, spikenav.ros.ros2, spikenav.ros.ros1.link, spikenav.ros.ros1.sim\n"
        "import spikenav.ros.ros1.node, spikenav.ros.ros2.dds, spikenav.ros.ros2.env\n"
        f"print(sorted(m for m in {sorted(ONE_PLACE)!r} if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")]))},
    )
    assert out.stdout.strip() == "[]"
