"""The ROS master: is it there (with a timeout), start one, and follow it across restarts.

rospy waits forever for a master that is not there and never registers again with one that
restarted. The nodes here therefore check the master first (one line naming the URI tried
when it cannot be reached) and run a :class:`MasterWatch`: while the master is away the
peer-to-peer connections keep carrying data, and when a master answers again (the same one,
or a new process) every publisher and subscriber of the node is registered with it anew.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import threading
import time
import xmlrpc.client
from pathlib import Path
from typing import Any

from spikenav.core.errors import SpikenavError
from spikenav.ros.ros1.rospy_lib import rospy, topic_manager


class MasterUnreachableError(SpikenavError):
    """No ROS master answers at the URI tried."""


class _TimeoutTransport(xmlrpc.client.Transport):
    def __init__(self, timeout: float):
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def rpc_reply(reply: object) -> tuple[int, str, Any]:
    """``(code, status message, value)`` of a ROS master or slave API call.

    The value is whatever the call returns over XML-RPC (a pid, a parameter, a list of topics).

    Raises
    ------
    ValueError
        The reply is not such a triple.
    """
    if not (isinstance(reply, (list, tuple)) and len(reply) == 3):
        raise ValueError(f"not a ROS API reply: {reply!r}")
    code, msg, value = reply
    return int(code), str(msg), value


def master_proxy(uri: str, timeout: float) -> xmlrpc.client.ServerProxy:
    """An XML-RPC proxy of the master (or a node's slave API) at ``uri`` whose calls give up after ``timeout`` s."""
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))


def get_param(uri: str, caller: str, key: str, default: Any) -> Any:
    """The master's parameter ``key`` as node ``caller`` asks for it; ``default`` when unset or unreachable."""
    try:
        code, _m, value = rpc_reply(master_proxy(uri, 2.0).getParam(caller, key))
    except (OSError, xmlrpc.client.Error, ValueError):
        return default
    return value if code == 1 else default


def set_param(uri: str, caller: str, key: str, value: Any) -> None:
    """Set the master's parameter ``key`` as node ``caller`` (nothing when the master is unreachable)."""
    try:
        master_proxy(uri, 2.0).setParam(caller, key, value)
    except (OSError, xmlrpc.client.Error):
        pass


def master_uri(env: dict | None = None) -> str:
    """``ROS_MASTER_URI`` from ``env`` (default the process environment), or ROS's default."""
    found = (os.environ if env is None else env).get("ROS_MASTER_URI")
    return found or "http://localhost:11311"


def master_pid(uri: str, timeout: float = 1.0) -> int | None:
    """The master's process id, or None when nothing answers at ``uri`` within ``timeout`` s."""
    proxy = master_proxy(uri, timeout)
    try:
        code, _msg, pid = rpc_reply(proxy.getPid("/spikenav_probe"))
    except (OSError, xmlrpc.client.Error, ValueError):
        return None
    return int(pid) if code == 1 else None


def wait_for_master(uri: str, timeout: float) -> int:
    """Block until a master answers at ``uri``; its pid.

    Raises
    ------
    MasterUnreachableError
        Nothing answered within ``timeout`` seconds.
    """
    deadline = time.monotonic() + max(float(timeout), 0.0)
    while True:
        pid = master_pid(uri, timeout=min(1.0, max(timeout, 0.1)))
        if pid is not None:
            return pid
        if time.monotonic() >= deadline:
            raise MasterUnreachableError(
                f"no ROS master at {uri} (ROS_MASTER_URI) within {timeout:g} s; "
                "start one with `roscore` or set ROS_MASTER_URI"
            )
        time.sleep(0.1)


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port nobody listens on right now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


class Master:
    """A ``rosmaster --core`` of our own on a loopback port, in its own process group.

    Parameters
    ----------
    home : Path
        ``ROS_HOME`` / ``ROS_LOG_DIR`` go below it.
    port : int, optional
        Default: a free port.

    Examples
    --------
    >>> with Master(tmp_path) as m:            # doctest: +SKIP
    ...     env = m.env()                      # ROS_MASTER_URI=http://127.0.0.1:PORT, ...
    """

    def __init__(self, home: str | Path, port: int | None = None):
        self.home = Path(home)
        self.port = int(port) if port else free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None

    def env(self, base: dict | None = None) -> dict:
        """An environment for nodes that talk to this master."""
        env = dict(os.environ if base is None else base)
        env.update(
            {
                "ROS_MASTER_URI": self.uri,
                "ROS_IP": "127.0.0.1",
                "ROS_HOME": str(self.home / "ros_home"),
                "ROS_LOG_DIR": str(self.home / "ros_log"),
            }
        )
        env.pop("ROS_HOSTNAME", None)
        return env

    def start(self, timeout: float = 20.0) -> Master:
        """Start the master and wait until it answers.

        Raises
        ------
        MasterUnreachableError
            It did not answer within ``timeout`` seconds (it is stopped again).
        """
        self.home.mkdir(parents=True, exist_ok=True)
        log = open(self.home / f"rosmaster_{self.port}.log", "ab")
        try:
            self.proc = subprocess.Popen(
                ["rosmaster", "--core", "-p", str(self.port), "-w", "2"],
                env=self.env(),
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        finally:
            log.close()
        try:
            wait_for_master(self.uri, timeout)
        except MasterUnreachableError:
            self.stop()
            raise
        return self

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 10.0) -> None:
        """Stop the master's process group (SIGTERM, then SIGKILL after ``timeout`` s)."""
        p, self.proc = self.proc, None
        if p is None or p.poll() is not None:
            return
        try:
            os.killpg(p.pid, sig)
            p.wait(timeout=timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(timeout=timeout)

    def __enter__(self) -> Master:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


class MasterWatch(threading.Thread):
    """Watch the master of a running rospy node; re-register the node when it comes back.

    Parameters
    ----------
    uri : str
        The master's URI.
    on_event : callable
        Called with one line when the master goes away and when it is back.
    period : float
        Seconds (wall clock) between checks.
    give_up_s : float or None
        After this long without a master, ``lost`` is set (the node decides to stop).
    """

    def __init__(self, uri: str, on_event, period: float = 0.5, give_up_s: float | None = None):
        super().__init__(name="spikenav-master-watch", daemon=True)
        self.uri, self.on_event, self.period, self.give_up_s = uri, on_event, float(period), give_up_s
        self.pid = master_pid(uri)
        self.away_since: float | None = None
        self.lost = threading.Event()
        self.reregistered = 0
        self._stop = threading.Event()

    def stop(self) -> None:
        """Ask the watch thread to end after its current check."""
        self._stop.set()

    def run(self) -> None:
        """Poll the master every ``period`` s: report it gone (``lost`` after ``give_up_s``) and back, re-registering then."""
        while not self._stop.wait(self.period):
            pid = master_pid(self.uri, timeout=min(1.0, self.period * 2))
            now = time.monotonic()
            if pid is None:
                if self.away_since is None:
                    self.away_since = now
                    self.on_event(
                        f"ROS master at {self.uri} is not answering; carrying on over the open "
                        "connections and waiting for it"
                    )
                elif self.give_up_s is not None and now - self.away_since > self.give_up_s and not self.lost.is_set():
                    self.lost.set()
                    self.on_event(f"ROS master at {self.uri} gone for over {self.give_up_s:g} s")
                continue
            if self.away_since is not None or pid != self.pid:
                n = reregister(self.uri)
                self.reregistered += 1
                self.on_event(f"ROS master at {self.uri} is back (pid {pid}); registered {n} topics again")
            self.away_since, self.pid = None, pid


def reregister(uri: str) -> int:
    """Register every publisher and subscriber of this rospy node with the master at ``uri``.

    Returns the number of registrations made. New publishers found for our subscriptions are
    connected as rospy would on a ``publisherUpdate`` call.
    """
    tm = topic_manager()
    caller, node_uri = rospy().get_name(), rospy().core.get_node_uri()
    proxy = master_proxy(uri, 2.0)
    n = 0
    try:
        for name, type_ in tm.get_publications():
            proxy.registerPublisher(caller, name, type_, node_uri)
            n += 1
        for name, type_ in tm.get_subscriptions():
            code, _msg, pubs = rpc_reply(proxy.registerSubscriber(caller, name, type_, node_uri))
            n += 1
            if code == 1 and pubs:
                _connect_publishers(node_uri, name, pubs)
    except (OSError, xmlrpc.client.Error):
        return n
    return n


def _connect_publishers(node_uri: str, topic: str, uris: list[str]) -> None:
    # Tell this node about the publishers through its own slave API, as the master would.
    proxy = master_proxy(node_uri, 2.0)
    proxy.publisherUpdate("/master", topic, uris)
