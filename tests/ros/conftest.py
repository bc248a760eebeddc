"""Fixtures for the ROS tests: a real ``rosmaster`` per test on a free loopback port.

Without ROS 1 installed the tests skip with the install command as the reason; with
``SPIKENAV_REQUIRE_ROS=1`` (set by ``.ci/run``) they fail instead, so CI cannot skip them.
Every process a test starts is in its own process group and is killed at teardown; every
wait has a timeout.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spikenav.ros.ros1.env import INSTALL_HINT, missing_module

REPO = Path(__file__).resolve().parents[2]
SPIKENAV = [sys.executable, "-m", "spikenav.cli"]


def _ros_gate() -> None:
    name = missing_module()
    if name is None:
        return
    reason = f"{INSTALL_HINT} (`import {name}` failed)"
    if os.environ.get("SPIKENAV_REQUIRE_ROS") == "1":
        pytest.fail(f"SPIKENAV_REQUIRE_ROS=1 but {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture
def ros():
    """Skip (or fail under SPIKENAV_REQUIRE_ROS=1) when ROS 1 is not importable."""
    _ros_gate()


@pytest.fixture(scope="module")
def ros_module():
    """:func:`ros` for module-scoped fixtures (checked before their work starts)."""
    _ros_gate()


@pytest.fixture(scope="session")
def ros_session():
    """:func:`ros` for session-scoped fixtures (checked before their work starts)."""
    _ros_gate()


class Proc:
    """A spikenav command run in its own process group, output to files."""

    def __init__(self, args, env, cwd: Path, name: str):
        self.out_path = cwd / f"{name}.out"
        self.err_path = cwd / f"{name}.err"
        with open(self.out_path, "wb") as out, open(self.err_path, "wb") as err:
            self.p = subprocess.Popen(
                SPIKENAV + [str(a) for a in args],
                env=env,
                cwd=cwd,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
                start_new_session=True,
            )

    @property
    def pid(self) -> int:
        return self.p.pid

    def wait(self, timeout: float) -> int:
        try:
            return self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(
                f"process did not finish within {timeout} s; stderr: {self.stderr()[-2000:]}"
            ) from None

    def kill(self, sig=signal.SIGKILL) -> None:
        if self.p.poll() is None:
            try:
                os.killpg(self.p.pid, sig)
            except ProcessLookupError:
                pass
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(timeout=10)

    def stop(self) -> None:
        """SIGINT (a clean shutdown), then SIGKILL after 10 s."""
        if self.p.poll() is None:
            try:
                os.killpg(self.p.pid, signal.SIGINT)
                self.p.wait(timeout=10)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                self.kill()

    def stdout(self) -> str:
        return self.out_path.read_text(errors="replace")

    def stderr(self) -> str:
        return self.err_path.read_text(errors="replace")


@pytest.fixture
def master(ros, tmp_path):
    """A real ``rosmaster --core`` on a free loopback port; stopped (process group) at teardown."""
    from spikenav.ros.ros1.master import Master

    m = Master(tmp_path / "master")
    m.start(timeout=30)
    try:
        yield m
    finally:
        m.stop()


@pytest.fixture
def spawn(tmp_path):
    """Start spikenav commands as processes; all are killed at teardown."""
    procs: list[Proc] = []

    def start(args, env, name: str) -> Proc:
        p = Proc(args, env, tmp_path, f"{name}{len(procs)}")
        procs.append(p)
        return p

    yield start
    for p in procs:
        p.kill()


def wait_until(pred, timeout: float, what: str, period: float = 0.1):
    """Poll ``pred`` until truthy (returned) or fail after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(period)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="session")
def park(ros_session, tmp_path_factory):
    """The park's untrained map and an in-process training run of the same seed (its
    calibration is the node's, its learning the yardstick). Built once per session (per
    worker); the tests only read it."""
    from spikenav.learning.agent import TrainConfig, train
    from spikenav.ros.ros1.simworld import SimWorld

    d = tmp_path_factory.mktemp("park")
    SimWorld("park", 0).start_model().save(d / "park.npz")
    train(d / "inproc", TrainConfig(trials=4, seed=0))
    return {"model": d / "park.npz", "config": d / "inproc" / "config.json", "inproc": d / "inproc"}
