"""``spikenav ros2 run`` against ``spikenav ros2 sim``: two processes, real DDS participants on 127.0.0.1.

Indoors, as on a map imported from Nav2: the model has no geographic origin and the pose
comes from TF (``map -> odom`` on /tf_static, ``odom -> base_link`` on /tf), under a Clearpath
namespace. A third participant (this test) reads what the node publishes for rviz2 and Nav2.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pytest

from .procs import calibration_file

NS = "/j100_0000"
T_RUN = 240


@pytest.fixture(scope="module")
def indoor(cyclone, tmp_path_factory):
    from spikenav.model import Model
    from spikenav.ros.ros1.simworld import SimWorld
    from spikenav.ros.ros2.topics import clearpath_file

    d = tmp_path_factory.mktemp("indoor")
    m = SimWorld("park", 0).start_model()
    Model(dataclasses.replace(m.graph, origin=None, latlon=None), m.layers, meta=m.meta).save(d / "indoor.npz")
    text = clearpath_file().read_text().replace('source = "gps"', 'source = "tf"')
    assert 'source = "tf"' in text
    (d / "indoor.toml").write_text(text)
    # the ready Clearpath file as shipped (GPS), with the park's origin since the model has none
    lat, lon = m.graph.origin
    (d / "gps.toml").write_text(clearpath_file().read_text() + f"\n[frame]\norigin = [{lat!r}, {lon!r}]\n")
    return {
        "model": d / "indoor.npz",
        "topics": d / "indoor.toml",
        "gps_topics": d / "gps.toml",
        "calibration": calibration_file(d),
    }


class Listener:
    """What the node publishes, read by a third participant."""

    def __init__(self):
        from spikenav.ros.ros2 import dds, msgs

        self.bus = dds.Bus(NS)
        self.readers = {
            "plan": self.bus.reader("spikenav/plan", msgs.Path, dds.LATCHED),
            "map": self.bus.reader("spikenav/learned_map", msgs.MarkerArray, dds.LATCHED),
            "cmd": self.bus.reader("cmd_vel", msgs.TwistStamped, dds.SENSOR),
            "goal": self.bus.reader("goal_pose", msgs.PoseStamped, dds.SENSOR),
        }
        self.got = {k: [] for k in self.readers}
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        from spikenav.ros.ros2 import msgs

        want = {"plan": msgs.Path, "map": msgs.MarkerArray, "cmd": msgs.TwistStamped, "goal": msgs.PoseStamped}
        while not self.stop.is_set():
            for k, r in self.readers.items():
                self.got[k] += [m for m in r.take(N=100) if isinstance(m, want[k])]
            time.sleep(0.02)

    def close(self):
        self.stop.set()
        self.thread.join(5)


def test_indoor_run_on_tf_without_origin_publishes_plan_map_and_commands(indoor, dds_env, spawn, tmp_path):
    """One trial on TF driven by cmd_vel, then the run resumed for a second trial on GPS (the
    shipped Clearpath file) driven by Nav2 goals (the simulator's stand-in answers goal_pose)."""
    from spikenav.model import load

    listener = Listener()
    try:
        spawn(
            [
                "ros2",
                "sim",
                "--seed",
                "0",
                "--namespace",
                NS,
                "--topics",
                indoor["topics"],
                "--wait",
                "90",
                "--calibration-drives",
                "2",
            ],
            dds_env,
            "sim",
        )
        run = tmp_path / "run"
        args = [
            "ros2",
            "run",
            "--model",
            indoor["model"],
            "--out",
            run,
            "--namespace",
            NS,
            "--use-sim-time",
            "--calibration",
            indoor["calibration"],
            "--wait",
            "90",
            "--json",
        ]
        node = spawn(
            [*args, "--topics", indoor["topics"], "--trials", "1", "--mcap", tmp_path / "run.mcap"], dds_env, "node"
        )
        assert node.wait(T_RUN) == 0, node.stderr()
        time.sleep(0.5)
        cmds, listener.got["cmd"] = listener.got["cmd"], []
        resumed = spawn(
            [
                *args,
                "--topics",
                indoor["gps_topics"],
                "--trials",
                "2",
                "--resume",
                "--drive",
                "goal",
                "--route-graph",
                tmp_path / "g.geojson",
            ],
            dds_env,
            "resumed",
        )
        assert resumed.wait(T_RUN) == 0, resumed.stderr()
        time.sleep(0.5)
    finally:
        listener.close()
    s = node.json()
    assert s["trials"] == 1 and s["timeouts"] == 0
    assert (run / "checkpoints" / "trial_0001.npz").exists()
    start, learned = load(indoor["model"]), load(run / "model.npz")
    assert learned.graph.origin is None
    assert not np.array_equal(start.layers.values, learned.layers.values), "nothing was learned"
    g = start.graph
    # the plan: nav_msgs/Path in frame map through neighbouring waypoints of the model
    assert listener.got["plan"], "no nav_msgs/Path on spikenav/plan"
    path = listener.got["plan"][-1]
    assert path.header.frame_id == "map" and len(path.poses) >= 2
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in path.poses])
    nodes = [int(np.argmin(np.hypot(*(g.xy - p).T))) for p in xy]
    assert np.array_equal(g.xy[nodes], xy)
    assert all(b in g.neighbours(a) for a, b in zip(nodes, nodes[1:]))
    # the learned layers as markers, the waypoints among them
    markers = listener.got["map"][-1].markers
    assert {*start.layers.names, "combined", "waypoints"} <= {m.ns for m in markers}
    dots = next(m for m in markers if m.ns == "waypoints")
    assert np.array_equal(np.array([[p.x, p.y] for p in dots.points]), g.xy)
    assert all(len(m.points) == 2 * g.n_edges for m in markers if m.ns != "waypoints")
    # the Foxglove log of the first run (the shared writer, read back with the mcap library)
    from mcap.reader import make_reader

    with open(tmp_path / "run.mcap", "rb") as fh:
        summ = make_reader(fh).get_summary()
    counts = {c.topic: summ.statistics.channel_message_counts.get(i, 0) for i, c in summ.channels.items()}
    assert counts["/plan/path"] == 1 and counts["/drive/path"] == 1 and counts["/robot/pose"] > 10
    # the resumed run: trial 2 on top of trial 1, its legs sent to Nav2 as goal_pose at waypoints
    assert resumed.json()["trials"] == 2 and (run / "checkpoints" / "trial_0002.npz").exists()
    goals = listener.got["goal"]
    assert goals and {gl.header.frame_id for gl in goals} == {"map"}
    gxy = np.array([[gl.pose.position.x, gl.pose.position.y] for gl in goals])
    assert all(np.hypot(*(g.xy - p).T).min() == 0.0 for p in gxy)
    # the Route Server graph kept up to date: after the last trial, export-graph's document of the final model
    import json

    from spikenav.formats.nav2.geojson import geojson_doc

    doc = json.loads((tmp_path / "g.geojson").read_text())
    assert doc == json.loads(json.dumps(geojson_doc(learned)))
    assert any(f["properties"]["cost"] != 4 for f in doc["features"] if "startid" in f["properties"])
    # the first run's drive: geometry_msgs/TwistStamped on the namespaced cmd_vel, stamped on sim time
    assert len(cmds) > 10 and {c.header.frame_id for c in cmds} == {"base_link"}
    assert any(c.twist.linear.x > 0 for c in cmds)
    stamps = [c.header.stamp.sec + c.header.stamp.nanosec * 1e-9 for c in cmds]
    assert stamps == sorted(stamps) and stamps[-1] - stamps[0] <= s["sim_hours"] * 3600 + 60
