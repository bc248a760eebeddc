"""``spikenav ros run`` against ``spikenav ros sim`` over real topics and a real master.

Each test starts its own ``rosmaster`` (conftest), the simulated park as a ROS node and the
learning node, as separate processes. Every wait has a timeout; every process is killed at
teardown.
"""

from __future__ import annotations

import json
import re
import signal
import socket
import time

import numpy as np
import pytest

from spikenav.learning.agent import load_truth, mse_against_truth
from spikenav.model import load

from .conftest import wait_until
from .helpers import LOW_RATES, T_RUN, integrity, start_node, start_sim, store_rows, store_visits, summary


def _websocket_handshake(port: int) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(
            b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
            b"Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
        )
        return s.recv(4096)


def _checkpoints(run):
    return sorted(int(p.stem.split("_")[1]) for p in (run / "checkpoints").glob("trial_*.npz"))


def test_full_run_publishes_path_and_map_and_replays_to_the_same_readings(master, spawn, park, tmp_path):
    """Three trials at the rates of ros.md; the recorded inputs, read back with rosbags (the
    bag reader of learn-bag) and replayed through the shared robot (robot.replay.measure), give
    exactly the node's per-leg readings."""
    from spikenav.formats.bags.read import read_bag
    from spikenav.formats.bags.topics import TopicMap, Topics
    from spikenav.robot.replay import measure
    from spikenav.ros.ros1.topics import default_topics

    from .listen import Listener

    start_sim(master, spawn)
    run = tmp_path / "run"
    listener = Listener(master, ["/plan", "/spikenav/map"], tmp_path)
    node = start_node(
        master,
        spawn,
        park,
        run,
        "--trials",
        "3",
        "--json",
        "--record-inputs",
        tmp_path / "in.bag",
        "--mcap",
        tmp_path / "run.mcap",
    )
    seen = listener.result(timeout=T_RUN)
    assert node.wait(T_RUN) == 0, node.stderr()
    s = summary(node)
    assert s["trials"] == 3
    rows = store_rows(run)
    assert [r["trial"] for r in rows] == [1, 2, 3]
    assert integrity(run) == "ok"
    assert _checkpoints(run) == [1, 2, 3]
    model = load(run / "model.npz")
    assert model.meta["trials"] == 3 and model.graph.n_nodes == load(park["model"]).graph.n_nodes
    # learning happened: delays into the waypoints entered moved away from the initial 1.0
    assert not np.array_equal(model.layers.values, load(park["model"]).layers.values)
    # rviz topics: a nav_msgs/Path through waypoints of the map, and the learned map's markers
    assert seen["/plan"]["type"] == "nav_msgs/Path" and seen["/plan"]["n"] >= 2
    assert seen["/spikenav/map"]["type"] == "visualization_msgs/MarkerArray"
    assert {"current", "obstacle", "slope", "blocked", "combined", "waypoints"} <= set(seen["/spikenav/map"]["ns"])
    # the Foxglove log, read back with the mcap reader: channels, schemas, counts, time order
    from mcap.reader import make_reader

    with open(tmp_path / "run.mcap", "rb") as fh:
        reader = make_reader(fh)
        schemas = {
            c.topic: reader.get_summary().schemas[c.schema_id].name for c in reader.get_summary().channels.values()
        }
        counts, times = {}, []
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            times.append(message.log_time)
    assert schemas["/plan/path"] == "foxglove.PosesInFrame" and schemas["/layers/current"] == "foxglove.SceneUpdate"
    assert schemas["/robot/gps"] == "foxglove.LocationFix" and schemas["/plan/spike_wave"] == "foxglove.SceneUpdate"
    assert counts["/plan/path"] == counts["/plan/spike_wave"] == counts["/drive/path"] == 3
    assert counts["/layers/current"] == counts["/layers/blocked"] == 4 and counts["/waypoints"] == 1
    assert counts["/robot/pose"] >= 2 * s["sim_hours"] * 3600 * 0.5  # 2 Hz of robot time, give or take
    assert times == sorted(times)
    # replay
    graph = load(park["model"]).graph
    names = Topics(
        imu="/gx5/imu/data",
        scan="/scan",
        fix="/fone_gps/fix",
        fix_local="",
        feedback="/feedback",
        odometry="/odometry/filtered",
        cmd_vel="/cmd_vel",
        initialpose="/initialpose",
        plan="/plan",
        goal="",
        calibration="",
    )
    data = read_bag(tmp_path / "in.bag", TopicMap(topics=names), graph)
    legs = measure(data.streams, default_topics().robot_config(), graph.xy, intent=True)
    visits = store_visits(run)
    assert len(legs) == len(visits) > 0
    for leg, v in zip(legs, visits):
        r = leg.reading
        assert (r.node, r.from_node, r.ticks, r.slope_readings, r.obstacle_ticks) == (
            v["node"],
            v["from_node"],
            v["ticks"],
            v["slope_readings"],
            v["obstacle_ticks"],
        )
        assert r.current_mean_A == v["current_mean_A"] and r.slope_mean_rad == v["slope_mean_rad"]
        assert r.seconds == v["seconds"] and int(r.reached) == v["reached"]


def _learning(park, run):
    truth = load_truth(park["inproc"])
    e0 = mse_against_truth(load(park["model"]).layers, truth)
    e_in = mse_against_truth(load(park["inproc"] / "model.npz").layers, truth)
    e_ros = mse_against_truth(load(run / "model.npz").layers, truth)
    assert e0 - e_in > 0
    return e0 - e_in, e0 - e_ros


def test_learns_at_least_as_far_as_in_process_training(master, spawn, park, tmp_path):
    """Same seed, same calibration, same number of trials, one message per tick: the park moves
    exactly as in-process (fixes travel as latitude/longitude and are read back on the same
    millimetre grid; every message of a tick is in before the node answers it), so every trial
    is driven through the same waypoints, tick for tick, and the learned maps are equal. ``--settle``:
    under CI load a message can come more than the default second after its tick's clock; read as a
    silent stream, it would make this a test of the machine's speed."""
    start_sim(master, spawn, "--strict", *LOW_RATES)
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "4", "--settle", str(T_RUN), "--json")
    assert node.wait(T_RUN) == 0, node.stderr()
    drop_in, drop_ros = _learning(park, run)
    assert drop_ros >= drop_in, (drop_in, drop_ros)
    ours, theirs = store_visits(run), store_visits(park["inproc"])
    assert [(v["trial"], v["node"], v["ticks"]) for v in ours] == [(v["trial"], v["node"], v["ticks"]) for v in theirs]
    np.testing.assert_array_equal(
        load(run / "model.npz").layers.values, load(park["inproc"] / "model.npz").layers.values
    )


def test_learns_as_in_process_at_the_rates_of_ros_md(master, spawn, park, tmp_path):
    """Lock-step at ros.md's rates (IMU 100 Hz, feedback and odometry 50 Hz): the same drives as
    in-process, waypoint for waypoint and tick for tick; readings agree to rounding (a 50 Hz
    odometry is integrated in five steps), so the error falls as far. ``--strict``: the default
    lock-step gives up on a command after a few wall seconds, and a loaded CI machine can take
    that long to plan, which would make the comparison a test of the machine's speed (``--settle``
    likewise for a sensor message that comes late)."""
    start_sim(master, spawn, "--strict")
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "4", "--settle", str(T_RUN), "--json")
    assert node.wait(T_RUN) == 0, node.stderr()
    drop_in, drop_ros = _learning(park, run)
    assert drop_ros >= 0.95 * drop_in, (drop_in, drop_ros)
    ours, theirs = store_visits(run), store_visits(park["inproc"])
    first = [(v["node"], v["ticks"]) for v in ours if v["trial"] == 1]
    assert first == [(v["node"], v["ticks"]) for v in theirs if v["trial"] == 1]
    for a, b in zip(ours, theirs):
        if a["trial"] == 1:
            assert a["current_mean_A"] == pytest.approx(b["current_mean_A"], rel=1e-4)
            assert a["slope_mean_rad"] == pytest.approx(b["slope_mean_rad"], rel=1e-4)


def test_node_killed_mid_trial_resumes_with_no_trial_lost(master, spawn, park, tmp_path):
    start_sim(master, spawn, *LOW_RATES)
    run = tmp_path / "run"
    args = ("--trials", "4", "--resume", "--json")
    node = start_node(master, spawn, park, run, *args, "--live", "--port", "0", name="node_a")
    port = int(wait_until(lambda: re.search(r"ws://127.0.0.1:(\d+)", node.stderr()), 120, "the live server").group(1))
    assert _websocket_handshake(port).startswith(b"HTTP/1.1 101")  # a Foxglove client gets in
    wait_until(
        lambda: (run / "checkpoints").is_dir() and len(_checkpoints(run)) >= 2 or node.p.poll() is not None,
        T_RUN,
        "two trials",
    )
    time.sleep(1.0)  # into the next trial
    node.kill(signal.SIGKILL)
    before = store_rows(run)
    assert integrity(run) == "ok" and len(before) >= 2
    node = start_node(master, spawn, park, run, *args, name="node_b")
    assert node.wait(T_RUN) == 0, node.stderr()
    after = store_rows(run)
    assert [r["trial"] for r in after] == [1, 2, 3, 4]
    assert integrity(run) == "ok"
    for a, b in zip(before, after):  # the trials completed before the kill are kept as they were
        assert a == b
    assert _checkpoints(run) == [1, 2, 3, 4] and load(run / "model.npz").meta["trials"] == 4


def test_master_killed_and_restarted(master, spawn, park, tmp_path):
    """The data keeps flowing peer to peer; when a master answers again both nodes register anew."""
    from .helpers import published

    start_sim(master, spawn, *LOW_RATES)
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "6", "--json")
    wait_until(
        lambda: (run / "checkpoints").is_dir() and len(_checkpoints(run)) >= 1 or node.p.poll() is not None,
        T_RUN,
        "a trial",
    )
    master.stop(signal.SIGKILL)
    wait_until(lambda: "is not answering" in node.stderr(), 30, "the node to notice")
    master.start(timeout=30)  # a new master on the same port knows nothing ...
    wait_until(lambda: "is back" in node.stderr(), 30, "the node to register again")
    # ... until both nodes register again: the path (node) and the clock (sim) are known to it
    wait_until(lambda: published(master, "/plan") and published(master, "/clock"), 30, "registrations")
    assert node.wait(T_RUN) == 0, node.stderr()
    assert [r["trial"] for r in store_rows(run)] == [1, 2, 3, 4, 5, 6] and integrity(run) == "ok"


_OUTAGE = re.compile(r"trial (\d+): sensor outage \((.*?)\) on the leg (\d+) -> (\d+); the leg teaches nothing")


def _blocked_into(model, node: int) -> np.ndarray:
    g = model.graph
    return model.layers["blocked"][g.in_edges[g.in_indptr[node] : g.in_indptr[node + 1]]]


def test_gps_outage_teaches_nothing_and_the_leg_is_driven_again(master, spawn, park, tmp_path):
    """GPS silent from sim second 12 for 8 s: the robot stands still, the leg is reported as a
    sensor outage (not a timeout), is driven again once fixes come back and is reached; no
    blocked cost is learned from it and the run completes."""
    start_sim(master, spawn, "--silence", "fix@12+8", *LOW_RATES)
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "3", "--json")
    assert node.wait(T_RUN) == 0, node.stderr()
    outages = _OUTAGE.findall(node.stderr())
    assert len(outages) == 1 and "/fone_gps/fix" in outages[0][1], node.stderr()
    trial, frm, to = int(outages[0][0]), int(outages[0][2]), int(outages[0][3])
    assert "every sensor publishes again" in node.stderr()
    rows = {r["trial"]: r for r in store_rows(run)}
    assert sorted(rows) == [1, 2, 3]
    assert json.loads(rows[trial]["faults"]).get("legs_sensor_lost") == 1
    assert summary(node)["faults"].get("legs_sensor_lost") == 1
    visits = [v for v in store_visits(run) if v["trial"] == trial]
    # the lost leg is not stored; driven again, it is (reached, or a real timeout)
    again = [v for v in visits if v["from_node"] == frm and v["node"] == to]
    assert len(again) == 1, visits
    if not rows[trial]["timed_out"] or rows[trial]["timeout_node"] != to:
        assert again[0]["reached"] == 1
        model = load(run / "checkpoints" / f"trial_{trial:04d}.npz")
        assert np.all(_blocked_into(model, to) == 1.0)


def test_sensor_silent_for_good_stops_the_run_and_teaches_nothing(master, spawn, park, tmp_path):
    """GPS silent from sim second 12 on: the leg is a sensor outage (no blocked = 10 into its
    waypoint), the robot waits, and after 60 s of silence the run stops with one line naming the
    topic; the trials before are kept, the run resumable."""
    start_sim(master, spawn, "--silence", "fix@12", *LOW_RATES)
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "3")
    assert node.wait(T_RUN) == 2
    lines = [ln for ln in node.stderr().splitlines() if "error" in ln]
    assert len(lines) == 1 and "/fone_gps/fix" in lines[0] and "--resume" in lines[0], node.stderr()
    outages = _OUTAGE.findall(node.stderr())
    assert len(outages) == 1, node.stderr()
    to = int(outages[0][3])
    assert integrity(run) == "ok"
    cks = _checkpoints(run)
    model = load(run / "checkpoints" / f"trial_{cks[-1]:04d}.npz") if cks else load(park["model"])
    timeouts = {r["timeout_node"] for r in store_rows(run) if r["timed_out"]}
    if to not in timeouts:
        assert np.all(_blocked_into(model, to) == 1.0)


def test_nan_fixes_and_time_jumping_back(master, spawn, park, tmp_path):
    """A third of the fixes NaN, and the clock set 20 s back mid-run: the trials complete, the
    NaN fixes are counted as held, legs count only forward time."""
    start_sim(master, spawn, "--faults", "gps_dropout=0.3", "--time-jump", "15:20", *LOW_RATES)
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "2", "--json")
    assert node.wait(T_RUN) == 0, node.stderr()
    s = summary(node)
    assert s["trials"] == 2 and s["faults"].get("gps_held", 0) > 0
    assert "clock went back" in node.stderr()
    visits = store_visits(run)
    assert visits and all(v["seconds"] >= 0 for v in visits)
    rows = store_rows(run)
    assert all(r["sim_seconds"] > 0 for r in rows) and rows[0]["sim_time_s"] < rows[1]["sim_time_s"]


def test_drive_by_move_base_goals(master, spawn, park, tmp_path):
    """--drive move_base: the node sends each leg's waypoint as a goal and counts the control
    ticks from the cmd_vel move_base publishes (here the simulator's stand-in)."""
    sim = start_sim(master, spawn, *LOW_RATES, "--record", tmp_path / "sim.bag")
    run = tmp_path / "run"
    node = start_node(master, spawn, park, run, "--trials", "2", "--drive", "move_base", "--json")
    assert node.wait(T_RUN) == 0, node.stderr()
    sim.stop()  # SIGINT: the simulator closes its bag
    from rosbags.highlevel import AnyReader

    from spikenav.formats.bags.msgtypes import typestore

    with AnyReader([tmp_path / "sim.bag"], default_typestore=typestore(False)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
        wanted = {"/gx5/imu/data", "/scan", "/tf", "/tf_static", "/odometry/filtered", "/fone_gps/fix", "/feedback"}
        msgs = {t: [] for t in wanted}
        for c, t, raw in reader.messages([c for c in reader.connections if c.topic in wanted]):
            msgs[c.topic].append(reader.deserialize(raw, c.msgtype))
    _looks_like_a_robot(msgs)
    assert types["/fone_gps/fix"] == "sensor_msgs/msg/NavSatFix" and types["/feedback"] == "jackal_msgs/msg/Feedback"
    assert types["/gx5/imu/data"] == "sensor_msgs/msg/Imu" and types["/scan"] == "sensor_msgs/msg/LaserScan"
    assert counts["/gx5/imu/data"] == counts["/scan"] > 0 and counts["/odometry/filtered"] > 0
    rows = store_rows(run)
    assert [r["trial"] for r in rows] == [1, 2] and integrity(run) == "ok"
    visits = store_visits(run)
    assert visits and all(v["ticks"] > 0 for v in visits)
    assert sum(v["reached"] for v in visits) >= 1


def _looks_like_a_robot(msgs):
    """The simulator's messages read by rosbags: a gyro that turns with the robot, gravity on the
    accelerometer, the Jackal LiDAR's range, and a TF tree holding every frame the messages name."""
    g = 9.80665
    imu = msgs["/gx5/imu/data"]
    acc = np.array([[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for m in imu])
    norm = np.linalg.norm(acc, axis=1)
    assert np.all(np.abs(norm - g) < 0.2 * g) and np.all(acc[:, 2] > 0.8 * g)  # upright: +g on z
    # gravity seen at the reported orientation: the x component is -g sin(pitch), up to the motion's
    q = np.array([[m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w] for m in imu])
    up_x = 2 * (q[:, 0] * q[:, 2] - q[:, 3] * q[:, 1])
    assert np.median(np.abs(acc[:, 0] - g * up_x)) < 0.5
    gyro_z = np.array([m.angular_velocity.z for m in imu])
    assert np.max(np.abs(gyro_z)) > 0.1  # it turns
    # the gyro's yaw rate integrates to the heading change of the orientation
    yaw = np.unwrap(np.arctan2(2 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]), 1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2)))
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in imu])
    last = np.r_[np.diff(stamps) > 0.02, True]  # one reading per tick (the repeats share a value)
    yaw_t, gz, ts = yaw[last], gyro_z[last], stamps[last]
    np.testing.assert_allclose(np.diff(yaw_t), gz[1:] * np.diff(ts), atol=0.02)
    scans = msgs["/scan"]
    assert scans and all(m.range_max == 20.0 and m.range_min < 0.5 for m in scans)
    edges = {(t.header.frame_id, t.child_frame_id) for m in msgs["/tf"] + msgs["/tf_static"] for t in m.transforms}
    assert {("map", "odom"), ("odom", "base_link")} <= edges
    tree = {c: p for p, c in edges}
    named = {m.header.frame_id for topic in wanted_frames(msgs) for m in msgs[topic]}
    for frame in named:  # every frame a message is in reaches map through /tf
        f = frame
        for _ in range(5):
            f = tree.get(f, f)
        assert f == "map", (frame, edges)


def wanted_frames(msgs):
    return ["/gx5/imu/data", "/scan", "/odometry/filtered", "/fone_gps/fix", "/feedback"]


def test_calibration_drives_on_the_robot(master, spawn, park, tmp_path):
    """Without --calibration the robot first makes random calibration drives and fits the bands."""
    import json

    start_sim(master, spawn, *LOW_RATES)
    run = tmp_path / "run"
    node = spawn(
        [
            "ros",
            "run",
            "--model",
            park["model"],
            "--out",
            run,
            "--calibration-drives",
            "3",
            "--trials",
            "1",
            "--wait",
            "20",
        ],
        master.env(),
        "node",
    )
    assert node.wait(T_RUN) == 0, node.stderr()
    cal = json.loads((run / "config.json").read_text())["calibration"]
    assert node.stderr().count("calibration drive") == 3
    assert cal["current"]["sd"] > 0 and cal["slope"]["mean"] > 0 and cal["obstacle"]["mean"] > 0
    assert [r["trial"] for r in store_rows(run)] == [1]


def test_the_paper_robot_starts_on_the_release_bands_without_calibration_drives(master, spawn, park, tmp_path):
    """No --calibration and the authors' Jackal topic map: the released code's fixed bands, no drives."""
    import json

    from spikenav.worlds.park.calibration import release_calibration

    start_sim(master, spawn, *LOW_RATES)
    run = tmp_path / "run"
    node = spawn(
        ["ros", "run", "--model", park["model"], "--out", run, "--trials", "1", "--wait", "20"], master.env(), "node"
    )
    assert node.wait(T_RUN) == 0, node.stderr()
    assert "calibration drive" not in node.stderr()
    saved = json.loads((run / "config.json").read_text())
    assert saved["ros"]["calibration"] == "release bands"
    assert saved["calibration"] == {k: v.to_dict() for k, v in release_calibration().items()}
    assert [r["trial"] for r in store_rows(run)] == [1]


def test_topic_never_publishes_and_wrong_type(master, spawn, park, tmp_path):
    # the simulator publishes its scan on the node's fix topic and its fix elsewhere
    sim_topics = tmp_path / "sim.toml"
    sim_topics.write_text('[topics]\nscan = "/fone_gps/fix"\nfix = "/gps/fix"\n')
    start_sim(master, spawn, "--topics", sim_topics, *LOW_RATES)
    node = start_node(master, spawn, park, tmp_path / "a", "--trials", "1")
    assert node.wait(60) == 2
    line = node.stderr().strip()
    assert len(line.splitlines()) == 1 and "/fone_gps/fix" in line and "sensor_msgs/LaserScan" in line, line
    assert not (tmp_path / "a").exists()
    node_topics = tmp_path / "node.toml"
    node_topics.write_text('[topics]\nscan = "/nothing"\nfix = "/gps/fix"\n')
    node = start_node(master, spawn, park, tmp_path / "b", "--trials", "1", "--topics", node_topics, "--wait", "3")
    assert node.wait(60) == 2
    line = node.stderr().strip()
    assert len(line.splitlines()) == 1 and "/nothing" in line and "no message" in line, line
    assert not (tmp_path / "b").exists()
