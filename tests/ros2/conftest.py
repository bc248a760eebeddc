"""Gates for the ROS 2 tests: the ``cyclonedds`` binding (``make ros2`` / the ``ros2`` extra) and,
for the peer tests, Debian's Fast DDS (``libfastrtps-dev``, ``fastddsgen``).

Without them the tests skip with the install command as the reason; with
``SPIKENAV_REQUIRE_ROS2=1`` (set by ``.ci/run``) they fail instead. DDS stays on the loopback
interface: every test process gets ``CYCLONEDDS_URI`` (127.0.0.1, no multicast) and its own
``ROS_DOMAIN_ID`` (from a range of its own per pytest-xdist worker).
"""

from __future__ import annotations

import importlib.util
import os
import shutil

import pytest

HINT = "ROS 2 over DDS needs `make ros2` (pip extra `ros2`: cyclonedds; apt: libfastrtps-dev fastddsgen g++)"


def gate(what: str, ok: bool) -> None:
    if ok:
        return
    reason = f"{HINT}; {what} is missing"
    if os.environ.get("SPIKENAV_REQUIRE_ROS2") == "1":
        pytest.fail(f"SPIKENAV_REQUIRE_ROS2=1 but {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def cyclone():
    """Skip (fail under SPIKENAV_REQUIRE_ROS2=1) without the cyclonedds and rosbags modules."""
    for mod in ("cyclonedds", "rosbags"):
        gate(f"the Python module {mod}", importlib.util.find_spec(mod) is not None)


@pytest.fixture(scope="session")
def fastdds(cyclone):
    """Skip (fail under SPIKENAV_REQUIRE_ROS2=1) without fastddsgen, g++ and the Fast DDS headers."""
    gate("fastddsgen", shutil.which("fastddsgen") is not None)
    gate("g++", shutil.which("g++") is not None)
    gate("libfastrtps-dev", os.path.exists("/usr/include/fastdds/dds/domain/DomainParticipant.hpp"))


from .procs import spawn  # noqa: E402,F401  (a fixture)

_next_domain = [int(os.environ.get("SPIKENAV_TEST_DOMAIN_BASE", "60"))]


def _domain(n: int) -> int:
    """Domain 20..219; under pytest-xdist each worker draws from a range of its own."""
    workers = max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0")[2:] or 0) % workers
    span = 200 // workers
    return 20 + worker * span + n % span


@pytest.fixture
def dds_env(cyclone, monkeypatch):
    """Loopback DDS on a domain of its own (for in-process participants and child processes)."""
    from spikenav.ros.ros2.dds import loopback_uri

    _next_domain[0] += 1
    env = {"CYCLONEDDS_URI": loopback_uri(), "ROS_DOMAIN_ID": str(_domain(_next_domain[0]))}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    return env
