"""A real rospy subscriber in its own process: the first message of each topic, summarised."""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = r"""
import json, sys, threading
import rospy, roslib.message
topics = sys.argv[1:]
rospy.init_node("spikenav_test_listener", disable_signals=True, disable_rosout=True)
out, done = {}, threading.Event()
def cb(raw, topic):
    if topic in out:
        return
    ty = raw._connection_header["type"]
    msg = roslib.message.get_message_class(ty)().deserialize(raw._buff)
    d = {"type": ty}
    if ty == "nav_msgs/Path":
        d["n"] = len(msg.poses)
        d["xy"] = [[p.pose.position.x, p.pose.position.y] for p in msg.poses]
    elif ty == "visualization_msgs/MarkerArray":
        d["ns"] = sorted({m.ns for m in msg.markers})
        d["points"] = sum(len(m.points) for m in msg.markers)
    out[topic] = d
    if len(out) == len(topics):
        done.set()
subs = [rospy.Subscriber(t, rospy.AnyMsg, cb, callback_args=t) for t in topics]
done.wait(float(sys.stdin.readline() or 60))
print(json.dumps(out))
sys.stdout.flush()
rospy.signal_shutdown("done")
"""


class Listener:
    """Start listening now (the topics may appear later); :meth:`result` waits for the summary."""

    def __init__(self, master, topics, cwd):
        self.topics = list(topics)
        self.p = subprocess.Popen(
            [sys.executable, "-c", SCRIPT, *self.topics],
            env=master.env(),
            cwd=cwd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )

    def result(self, timeout: float) -> dict:
        try:
            out, err = self.p.communicate(f"{timeout}\n", timeout=timeout + 30)
        except subprocess.TimeoutExpired:
            self.p.kill()
            raise AssertionError("the test listener did not finish") from None
        got = json.loads(out.strip().splitlines()[-1]) if out.strip() else {}
        missing = [t for t in self.topics if t not in got]
        assert not missing, f"no message on {missing}; listener stderr: {err[-2000:]}"
        return got
