"""Every message type the node uses, both ways, with a peer on another DDS (Fast DDS, C++).

The peer (:mod:`tests.ros2.peer`) is generated from rosbags' Jazzy definitions, not from
spikenav's; it deserializes what spikenav's Cyclone DDS participant wrote into its own C++
classes and writes them back. Every field spikenav reads back must equal what rosbags' fill
put in, and the peer's own print of a NavSatFix latitude must be exact.
"""

from __future__ import annotations

import subprocess
import threading
import time

import pytest

from .fill import Counter, fill, same_fields


@pytest.fixture(scope="session")
def peer_exe(fastdds):
    from spikenav.ros.ros2.dds import typestore
    from spikenav.ros.ros2.msgs import TOPIC_TYPES

    from .peer import build

    return build(typestore(), TOPIC_TYPES)


class Lines:
    """The peer's stdout, line by line, collected by a thread."""

    def __init__(self, proc):
        self.lines: list[str] = []
        self.cv = threading.Condition()
        threading.Thread(target=self._read, args=(proc,), daemon=True).start()

    def _read(self, proc):
        for line in proc.stdout:
            with self.cv:
                self.lines.append(line.strip())
                self.cv.notify_all()

    def wait_for(self, text: str, timeout: float) -> bool:
        with self.cv:
            return self.cv.wait_for(lambda: text in self.lines, timeout)


def _wait(pred, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.05)
    return pred()


def test_every_type_round_trips_through_fast_dds(peer_exe, dds_env):
    import os

    from spikenav.ros.ros2.dds import Bus, typestore
    from spikenav.ros.ros2.msgs import TOPIC_TYPES, TYPES

    proc = subprocess.Popen(
        [str(peer_exe), dds_env["ROS_DOMAIN_ID"]],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, **dds_env},
        start_new_session=True,
    )
    try:
        out = Lines(proc)
        assert out.wait_for("ready", 30), proc.stderr.read() if proc.poll() is not None else "peer not ready"
        store = typestore()
        bus = Bus()
        pairs = [
            (bus.writer(f"/spikenav_peer/in/{n}", TYPES[t]), bus.reader(f"/spikenav_peer/out/{n}", TYPES[t]))
            for n, t in enumerate(TOPIC_TYPES)
        ]
        assert _wait(
            lambda: all(w.get_matched_subscriptions() and r.get_matched_publications() for w, r in pairs), 30
        ), "the Fast DDS peer's readers and writers were not discovered on 127.0.0.1"
        sent = {}
        for n, t in enumerate(TOPIC_TYPES):
            theirs = fill(store, t, Counter(100 + n), seq_len=3)
            sent[n] = theirs
            pairs[n][0].write(TYPES[t].deserialize(bytes(store.serialize_cdr(theirs, t))))
        got = {}

        def all_echoed() -> bool:
            for n, (_w, r) in enumerate(pairs):
                if n not in got:
                    for s in r.take(N=1):
                        got.setdefault(n, s)
            return len(got) == len(pairs)

        assert _wait(all_echoed, 30), f"no echo for {[TOPIC_TYPES[n] for n in range(len(pairs)) if n not in got]}"
        for n, t in enumerate(TOPIC_TYPES):
            assert same_fields(sent[n], got[n]) == [], t
        k = TOPIC_TYPES.index("sensor_msgs/msg/NavSatFix")
        assert out.wait_for(f"lat {k} {sent[k].latitude!r}", 5) or any(
            line.startswith(f"lat {k} ") and float(line.split()[2]) == sent[k].latitude for line in out.lines
        )
    finally:
        proc.stdin.close()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
