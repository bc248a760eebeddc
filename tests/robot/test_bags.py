"""Bags: train --bag then learn-bag gives the run's model bytes (ROS 1, ROS 2 SQLite, ROS 2 MCAP);
a bag written by someone else with rosbags (other names, rates, extra topics, gaps) is learned
through a TOML mapping; bad bags and mappings fail with one line and exit 2."""

import csv
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

rosbags = pytest.importorskip("rosbags")

from spikenav.cli.main import main  # noqa: E402
from spikenav.core.layers import STANDARD_LAYERS, CostLayers  # noqa: E402
from spikenav.learning.agent import TrainConfig, train  # noqa: E402
from spikenav.model import Model, load  # noqa: E402
from spikenav.runs.recording import Recording  # noqa: E402
from spikenav.worlds import make_world  # noqa: E402


def sha(p):
    return hashlib.sha256(Path(p).read_bytes()).hexdigest()


@pytest.mark.parametrize("fmt,faults", [("ros1", "harsh"), ("sqlite3", ""), ("mcap", "mild")])
def test_round_trip_gives_the_in_process_model(tmp_path, fmt, faults):
    bag = tmp_path / ("drive.bag" if fmt == "ros1" else "drive")
    run = tmp_path / "run"
    rec = Recording(bag=bag, bag_format=fmt)
    summary = train(run, TrainConfig(trials=5, seed=11), faults=faults or None, record=rec)
    # recording does not change the run
    plain = train(tmp_path / "plain", TrainConfig(trials=5, seed=11), faults=faults or None)
    assert sha(summary.model) == sha(plain.model)
    assert rec.bag_info["format"] == fmt and rec.bag_info["messages"]["plan"] == 5
    code = main(
        [
            ("learn-bag"),
            str(bag),
            "--model",
            str(run / "start_model.npz"),
            "-o",
            str(tmp_path / "m2.npz"),
            "--table",
            str(tmp_path / "legs.json"),
            "--json",
        ]
    )
    assert code == 0
    assert sha(tmp_path / "m2.npz") == sha(summary.model)
    # the per-leg table holds the readings the run stored
    import sqlite3

    visits = (
        sqlite3.connect(run / "trials.sqlite")
        .execute("SELECT ticks, current_mean_A, slope_mean_rad, reached FROM visits ORDER BY trial, seq")
        .fetchall()
    )
    legs = json.loads((tmp_path / "legs.json").read_text())["legs"]
    assert [(r["ticks"], r["current_A"], r["slope_rad"], int(r["status"] == "reached")) for r in legs] == visits


def test_bag_has_real_types_headers_and_stamps(tmp_path):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "d.bag"
    train(tmp_path / "run", TrainConfig(trials=2, seed=1), record=Recording(bag=bag))
    with AnyReader([bag]) as r:
        types = {c.topic: c.msgtype for c in r.connections}
        assert types["/gx5/imu/data"] == "sensor_msgs/msg/Imu" and types["feedback"] == "jackal_msgs/msg/Feedback"
        assert types["plan"] == "nav_msgs/msg/Path" and types["/fone_gps/fix"] == "sensor_msgs/msg/NavSatFix"
        last = {}
        for conn, t, raw in r.messages():
            msg = r.deserialize(raw, conn.msgtype)
            if hasattr(msg, "header"):
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                assert stamp == t  # header stamp = record time
                assert stamp >= last.get(conn.topic, 0)
                last[conn.topic] = stamp
            if conn.msgtype == "sensor_msgs/msg/Imu":
                q = msg.orientation
                assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1) < 1e-9
            if conn.msgtype == "jackal_msgs/msg/Feedback":
                assert len(msg.drivers) == 2 and msg.drivers[0].current >= 0


# ---------------------------------------------------------------- a bag recorded elsewhere
JACKAL = {
    "jackal_msgs/msg/DriveFeedback": "float32 current\nfloat32 bridge_temperature\nfloat32 motor_temperature\n"
    "float32 measured_speed\nfloat32 measured_travel\nbool driver_fault\n",
    "jackal_msgs/msg/Feedback": "std_msgs/Header header\njackal_msgs/DriveFeedback[2] drivers\nfloat32 pcb_temperature\n"
    "float32 mcu_temperature\nuint8 commanded_mode\nuint8 actual_mode\n",
}


def _store(ros1):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    types = {}
    for k, v in JACKAL.items():
        types.update(get_types_from_msg(v, k))
    ts.register(types)
    return ts


def write_foreign_bag(
    path,
    graph,
    ros1=True,
    out_of_order=False,
    obstacle_leg=1,
    blocked_leg=2,
    fixes_far=False,
    intent="path",
    imu_upside_down=False,
    imu_spikes=0,
):
    """A drive along four waypoints at 0.5 m/s: IMU 100 Hz (roll 0.02, nose up 0.03, gravity on
    the accelerometer), currents 50 Hz (left 2.0, right 1.25 A), fixes 5 Hz with a 3 s dropout, a
    20 Hz scan with an obstacle ahead on one leg, wheel odometry 50 Hz, the plan, extra topics;
    the last leg never arrives. ``imu_upside_down``: the IMU is turned pi about the forward axis
    (roll reads pi + 0.02, pitch and yaw mirrored, gravity -g on its z axis); ``imu_spikes``: that
    many readings roll 1.2 rad (beyond the tilt limit)."""
    import pymap3d
    from rosbags.rosbag1 import Writer as W1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as W2

    ts = _store(ros1)
    T = ts.types
    nodes = [graph.node((8, 8)), graph.node((8, 9)), graph.node((8, 10)), graph.node((8, 11))]
    xy = graph.xy[nodes]
    t0 = 1_600_000_000 * 10**9
    seq = [0]

    def hdr(t, frame="base"):
        st = T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9)
        seq[0] += 1
        return (
            T["std_msgs/msg/Header"](seq=seq[0], stamp=st, frame_id=frame)
            if ros1
            else T["std_msgs/msg/Header"](stamp=st, frame_id=frame)
        )

    def v3(x=0.0, y=0.0, z=0.0):
        return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def quat(roll, pitch, yaw):
        cr, sr, cp, sp, cy, sy = (
            math.cos(roll / 2),
            math.sin(roll / 2),
            math.cos(pitch / 2),
            math.sin(pitch / 2),
            math.cos(yaw / 2),
            math.sin(yaw / 2),
        )
        return T["geometry_msgs/msg/Quaternion"](
            x=sr * cp * cy - cr * sp * sy,
            y=cr * sp * cy + sr * cp * sy,
            z=cr * cp * sy - sr * sp * cy,
            w=cr * cp * cy + sr * sp * sy,
        )

    def pose(x, y, q=None):
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=q or T["geometry_msgs/msg/Quaternion"](x=0, y=0, z=0, w=1),
        )

    # the trajectory: straight legs at 0.5 m/s; the last leg stops halfway (blocked) for 60 s
    samples = []  # (t_ns, x, y, yaw, v, leg)
    t = t0
    for k in range(3):
        a, b = xy[k], xy[k + 1]
        yaw = math.atan2(b[1] - a[1], b[0] - a[0])
        L = float(np.hypot(*(b - a)))
        dur = (L / 0.5) if k != blocked_leg else 60.0
        n = int(dur * 100)
        for i in range(n):
            s = min(i / 100 * 0.5, L / 2 if k == blocked_leg else L)
            v = 0.5 if (k != blocked_leg or s < L / 2) else 0.0
            samples.append((t, a[0] + s * math.cos(yaw), a[1] + s * math.sin(yaw), yaw, v, k))
            t += 10**7
    msgs = []  # (topic, msgtype, t, msg)
    if intent == "goal":  # a goal per leg, sent as the robot arrives at the previous waypoint
        starts = [t0] + [samples[i][0] for i in range(1, len(samples)) if samples[i][5] != samples[i - 1][5]]
        for k, tg in enumerate(starts):
            msgs.append(
                (
                    "/move_base_simple/goal",
                    "geometry_msgs/msg/PoseStamped",
                    tg - 10**6,
                    T["geometry_msgs/msg/PoseStamped"](
                        header=hdr(tg - 10**6, "map"), pose=pose(float(xy[k + 1][0]), float(xy[k + 1][1]))
                    ),
                )
            )
    if intent == "path":
        msgs.append(
            (
                "/nav/global_plan",
                "nav_msgs/msg/Path",
                t0 - 10**8,
                T["nav_msgs/msg/Path"](
                    header=hdr(t0 - 10**8, "map"),
                    poses=[
                        T["geometry_msgs/msg/PoseStamped"](header=hdr(t0 - 10**8, "map"), pose=pose(float(x), float(y)))
                        for x, y in xy
                    ],
                ),
            )
        )
    origin = graph.origin
    for i, (t, x, y, yaw, v, leg) in enumerate(samples):
        roll = 1.2 if i < imu_spikes else 0.02
        q = quat(math.pi + roll, 0.03, -yaw) if imu_upside_down else quat(roll, -0.03, yaw)
        msgs.append(
            (
                "/jackal/imu",
                "sensor_msgs/msg/Imu",
                t,
                T["sensor_msgs/msg/Imu"](
                    header=hdr(t, "imu"),
                    orientation=q,
                    orientation_covariance=np.zeros(9),
                    angular_velocity=v3(),
                    angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=v3(z=-9.81 if imu_upside_down else 9.81),
                    linear_acceleration_covariance=np.zeros(9),
                ),
            )
        )
        if i % 2 == 0:
            d = T["jackal_msgs/msg/DriveFeedback"]
            drv = [
                d(
                    current=2.0,
                    bridge_temperature=0,
                    motor_temperature=0,
                    measured_speed=0,
                    measured_travel=0,
                    driver_fault=False,
                ),
                d(
                    current=1.25,
                    bridge_temperature=0,
                    motor_temperature=0,
                    measured_speed=0,
                    measured_travel=0,
                    driver_fault=False,
                ),
            ]
            msgs.append(
                (
                    "/jackal/status/feedback",
                    "jackal_msgs/msg/Feedback",
                    t,
                    T["jackal_msgs/msg/Feedback"](
                        header=hdr(t),
                        drivers=drv,
                        pcb_temperature=30,
                        mcu_temperature=30,
                        commanded_mode=1,
                        actual_mode=1,
                    ),
                )
            )
            tw = T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=v3(v), angular=v3()), covariance=np.zeros(36)
            )
            msgs.append(
                (
                    "/wheel_odom",
                    "nav_msgs/msg/Odometry",
                    t,
                    T["nav_msgs/msg/Odometry"](
                        header=hdr(t, "odom"),
                        child_frame_id="base",
                        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(0.0, 0.0), covariance=np.zeros(36)),
                        twist=tw,
                    ),
                )
            )
        if i % 5 == 0:
            ranges = np.full(541, np.inf, np.float32)
            if leg == obstacle_leg:
                ranges[262:280] = 1.5  # a run of 18 beams, 1.5 m ahead
            msgs.append(
                (
                    "/front/scan",
                    "sensor_msgs/msg/LaserScan",
                    t,
                    T["sensor_msgs/msg/LaserScan"](
                        header=hdr(t, "laser"),
                        angle_min=-2.356,
                        angle_max=2.356,
                        angle_increment=math.radians(0.5),
                        time_increment=0.0,
                        scan_time=0.05,
                        range_min=0.05,
                        range_max=30.0,
                        ranges=ranges,
                        intensities=np.zeros(0, np.float32),
                    ),
                )
            )
        if i % 20 == 0 and not (1_000 <= i < 1_300):  # 5 Hz, a 3 s dropout
            fx, fy = (x + 100.0, y + 100.0) if fixes_far else (x, y)
            lat, lon, _ = pymap3d.enu2geodetic(fx, fy, 0.0, origin[0], origin[1], 0.0)
            msgs.append(
                (
                    "/gps/fix",
                    "sensor_msgs/msg/NavSatFix",
                    t,
                    T["sensor_msgs/msg/NavSatFix"](
                        header=hdr(t, "gps"),
                        status=T["sensor_msgs/msg/NavSatStatus"](status=0, service=1),
                        latitude=float(lat),
                        longitude=float(lon),
                        altitude=0.0,
                        position_covariance=np.zeros(9),
                        position_covariance_type=0,
                    ),
                )
            )
        if i % 100 == 0:
            msgs.append(("/rosout_agg", "std_msgs/msg/String", t, T["std_msgs/msg/String"](data="hello")))
    msgs.sort(key=lambda m: m[2])
    if out_of_order:  # two fixes swapped
        fixes = [k for k, m in enumerate(msgs) if m[0] == "/gps/fix"]
        a, b = fixes[3], fixes[4]
        ta, tb = msgs[a][3].header.stamp, msgs[b][3].header.stamp
        msgs[a][3].header.stamp, msgs[b][3].header.stamp = tb, ta
    if ros1:
        w = W1(path)
    else:
        w = W2(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with w:
        conns = {}
        for topic, mt, t, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, mt, typestore=ts)
            data = ts.serialize_ros1(msg, mt) if ros1 else ts.serialize_cdr(msg, mt)
            w.write(conns[topic], t, data)
    return nodes


MAPPING = """
[topics]
imu = "/jackal/imu"
feedback = "/jackal/status/feedback"
fix = "/gps/fix"
fix_local = ""
odometry = "/wheel_odom"
scan = "/front/scan"
cmd_vel = ""
plan = "/nav/global_plan"
"""


def _start_model(path):
    w = make_world("park", seed=0)
    m = Model(w.graph, CostLayers(w.graph.n_edges, STANDARD_LAYERS), meta={"source": "test"})
    m.save(path)
    return w.graph


@pytest.mark.parametrize("ros1", [True, False])
def test_a_bag_recorded_elsewhere_through_a_mapping(tmp_path, ros1, capsys):
    graph = _start_model(tmp_path / "m.npz")
    bag = tmp_path / ("foreign.bag" if ros1 else "foreign")
    nodes = write_foreign_bag(bag, graph, ros1=ros1)
    (tmp_path / "map.toml").write_text(MAPPING)
    cal = tmp_path / "cal.json"
    cal.write_text(
        json.dumps(
            {
                "current": {"mean": 1.0, "sd": 0.5},
                "obstacle": {"mean": 0.5, "sd": 0.25},
                "slope": {"mean": 0.05, "sd": 0.02},
            }
        )
    )
    code = main(
        [
            "learn-bag",
            str(bag),
            "--model",
            str(tmp_path / "m.npz"),
            "-o",
            str(tmp_path / "m2.npz"),
            "--topics",
            str(tmp_path / "map.toml"),
            "--calibration",
            str(cal),
            "--json",
        ]
    )
    assert code == 0, capsys.readouterr().err
    rows = list(csv.DictReader(open(tmp_path / "m2.legs.csv")))
    assert [(int(r["to_row"]), int(r["to_col"])) for r in rows] == [graph.cell(n) for n in nodes[1:]]
    assert [r["status"] for r in rows] == ["reached", "reached", "timeout"]
    for r in rows:
        assert float(r["current_A"]) == 1.25  # min(left, right), float32 exact
        assert float(r["slope_rad"]) == pytest.approx(0.05, abs=1e-9)  # |roll| + |pitch| from the quaternion
    # the obstacle is in view along the second stretch; the replayed leg begins 0.9 m (reach) before
    # that stretch does and ends 0.9 m before its end, so it sees the obstacle for (5 - 0.9) / 5 of its ticks
    assert float(rows[0]["obstacle_fraction"]) == 0.0
    assert float(rows[1]["obstacle_fraction"]) == pytest.approx(1 - 0.9 / 5.0, abs=0.02)
    # each leg lasts about 5 m at 0.5 m/s minus the reach radius; the blocked one 45 s
    assert 7.0 < float(rows[0]["seconds"]) < 10.5 and float(rows[2]["seconds"]) == pytest.approx(45.0, abs=0.02)
    m2 = load(tmp_path / "m2.npz")
    g = m2.graph
    into = g.in_edges[g.in_indptr[nodes[3]] : g.in_indptr[nodes[3] + 1]]
    assert np.all(m2.layers["blocked"][into] == 10.0)  # the timeout marks the waypoint blocked
    into1 = g.in_edges[g.in_indptr[nodes[1]] : g.in_indptr[nodes[1] + 1]]
    assert np.all(m2.layers["current"][into1] != load(tmp_path / "m.npz").layers["current"][into1])


def test_relative_mapping_names_match_the_absolute_names_rosbag_records(tmp_path, capsys):
    # `rosbag record` writes graph names ("/front/scan"); a mapping (and the defaults: "scan",
    # "feedback") may give them relative to the root namespace: both name the same topic.
    graph = _start_model(tmp_path / "m.npz")
    write_foreign_bag(tmp_path / "f.bag", graph)
    outputs = []
    for i, mapping in enumerate([MAPPING, MAPPING.replace('"/', '"')]):
        (tmp_path / f"map{i}.toml").write_text(mapping)
        code = main(
            [
                "learn-bag",
                str(tmp_path / "f.bag"),
                "--model",
                str(tmp_path / "m.npz"),
                "-o",
                str(tmp_path / f"o{i}.npz"),
                "--topics",
                str(tmp_path / f"map{i}.toml"),
            ]
        )
        assert code == 0, capsys.readouterr().err
        outputs.append((tmp_path / f"o{i}.legs.csv").read_text())
    assert outputs[0] == outputs[1] and outputs[0].count("\n") == 4  # a header and the same three legs
    assert (tmp_path / "o0.npz").read_bytes() == (tmp_path / "o1.npz").read_bytes()


def test_goal_messages_are_intent(tmp_path, capsys):
    graph = _start_model(tmp_path / "m.npz")
    nodes = write_foreign_bag(tmp_path / "g.bag", graph, intent="goal")
    (tmp_path / "map.toml").write_text(MAPPING.replace('plan = "/nav/global_plan"', 'goal = "/move_base_simple/goal"'))
    code = main(
        [
            "learn-bag",
            str(tmp_path / "g.bag"),
            "--model",
            str(tmp_path / "m.npz"),
            "-o",
            str(tmp_path / "o.npz"),
            "--topics",
            str(tmp_path / "map.toml"),
            "--table",
            str(tmp_path / "legs.json"),
        ]
    )
    assert code == 0, capsys.readouterr().err
    legs = json.loads((tmp_path / "legs.json").read_text())["legs"]
    assert [(r["to_row"], r["to_col"]) for r in legs] == [graph.cell(n) for n in nodes[1:]]
    assert [r["status"] for r in legs] == ["reached", "reached", "timeout"]
    assert legs[1]["obstacle_fraction"] == 1.0  # this leg starts where the obstacle's stretch does
    m2 = load(tmp_path / "o.npz")
    into = m2.graph.in_edges[m2.graph.in_indptr[nodes[3]] : m2.graph.in_indptr[nodes[3] + 1]]
    assert np.all(m2.layers["blocked"][into] == 10.0)


def test_without_intent_only_reached_waypoints_count(tmp_path, capsys):
    graph = _start_model(tmp_path / "m.npz")
    nodes = write_foreign_bag(tmp_path / "f.bag", graph)
    (tmp_path / "map.toml").write_text(MAPPING.replace('plan = "/nav/global_plan"', 'plan = ""'))
    code = main(
        [
            "learn-bag",
            str(tmp_path / "f.bag"),
            "--model",
            str(tmp_path / "m.npz"),
            "-o",
            str(tmp_path / "o.npz"),
            "--topics",
            str(tmp_path / "map.toml"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 0, err
    assert "no planned path (intent)" in err and "only reached waypoints" in err
    rows = list(csv.DictReader(open(tmp_path / "o.legs.csv")))
    assert [r["status"] for r in rows] == ["reached", "reached"]
    assert [(int(r["to_row"]), int(r["to_col"])) for r in rows] == [graph.cell(n) for n in nodes[1:3]]


# ---------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def bad(tmp_path_factory):
    d = tmp_path_factory.mktemp("badbags")
    graph = _start_model(d / "m.npz")
    write_foreign_bag(d / "good.bag", graph)
    (d / "map.toml").write_text(MAPPING)
    raw = (d / "good.bag").read_bytes()
    (d / "truncated.bag").write_bytes(raw[: len(raw) // 3])
    (d / "corrupt.bag").write_bytes(raw[:200] + bytes(range(256)) * 40 + raw[10440:])
    (d / "garbage.bag").write_bytes(b"not a bag at all\n" * 50)
    write_foreign_bag(d / "order.bag", graph, out_of_order=True)
    write_foreign_bag(d / "far.bag", graph, fixes_far=True)
    (d / "unknown_keys.toml").write_text(MAPPING + "\n[imu]\nupside_down = false\nmount = 'flipped'\n")
    (d / "unknown_table.toml").write_text(MAPPING + "\n[lidar]\nbeams = 3\n")
    (d / "missing.toml").write_text(MAPPING.replace("/jackal/imu", "/no/such/imu"))
    (d / "wrongtype.toml").write_text(MAPPING.replace('imu = "/jackal/imu"', 'imu = "/wheel_odom"'))
    (d / "nofix.toml").write_text(MAPPING.replace('fix = "/gps/fix"', 'fix = ""'))
    (d / "unknown_type.toml").write_text(
        MAPPING.replace('feedback = "/jackal/status/feedback"', 'feedback = "/rosout_agg"')
    )
    (d / "broken.toml").write_text("[topics\nimu = ")
    return d


@pytest.mark.parametrize(
    "bag,mapping,needle",
    [
        ("truncated.bag", "map.toml", "not a readable bag"),
        ("corrupt.bag", "map.toml", "bag"),
        ("garbage.bag", "map.toml", "not a readable bag"),
        ("nothere.bag", "map.toml", "no such bag"),
        ("good.bag", "missing.toml", "not in the bag"),
        ("good.bag", "wrongtype.toml", "has type nav_msgs/msg/Odometry, expected sensor_msgs/msg/Imu"),
        ("good.bag", "nofix.toml", "no position fixes"),
        ("good.bag", "unknown_type.toml", "has type std_msgs/msg/String"),
        ("order.bag", "map.toml", "out of order"),
        ("far.bag", "map.toml", "no fix came within reach"),
        ("good.bag", "unknown_keys.toml", "unknown key(s) in [imu]: mount"),
        ("good.bag", "unknown_table.toml", "unknown table(s) lidar"),
        ("good.bag", "broken.toml", "not valid TOML"),
    ],
)
def test_bad_bags_and_mappings_fail_with_one_line(bad, bag, mapping, needle, capsys, tmp_path):
    out = tmp_path / "o.npz"
    code = main(
        ["learn-bag", str(bad / bag), "--model", str(bad / "m.npz"), "-o", str(out), "--topics", str(bad / mapping)]
    )
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err, err
    assert not out.exists() and not (tmp_path / "o.legs.csv").exists() and list(tmp_path.iterdir()) == []


def test_unknown_message_type_in_a_bag(tmp_path, capsys):
    # a topic whose type no typestore knows and whose definition the bag does not carry (ROS 2)
    from rosbags.rosbag2 import Writer

    _start_model(tmp_path / "m.npz")
    with Writer(tmp_path / "odd", version=9) as w:
        c = w.add_connection("/gps/fix", "acme_msgs/msg/Fix", msgdef="float64 x\n", rihs01="RIHS01_" + "0" * 64)
        w.write(c, 1, b"\x00\x01\x00\x00" + bytes(8))
    (tmp_path / "map.toml").write_text('[topics]\nfix = "/gps/fix"\n')
    code = main(
        [
            "learn-bag",
            str(tmp_path / "odd"),
            "--model",
            str(tmp_path / "m.npz"),
            "-o",
            str(tmp_path / "o.npz"),
            "--topics",
            str(tmp_path / "map.toml"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "acme_msgs/msg/Fix" in err


def test_train_bag_refuses_resume_and_an_existing_bag(tmp_path, capsys):
    assert main(["train", "--trials", "1", "--seed", "2", "--out", str(tmp_path / "r"), "--json"]) == 0
    capsys.readouterr()
    code = main(["train", "--trials", "2", "--out", str(tmp_path / "r"), "--resume", "--bag", str(tmp_path / "b.bag")])
    err = capsys.readouterr().err
    assert code == 2 and "not with --resume" in err
    (tmp_path / "b.bag").write_bytes(b"x")
    code = main(["train", "--trials", "1", "--out", str(tmp_path / "r2"), "--bag", str(tmp_path / "b.bag")])
    err = capsys.readouterr().err
    assert code == 2 and "exists" in err and not (tmp_path / "r2").exists()


def _learn_foreign(tmp_path, mapping, capsys, **bag):
    graph = _start_model(tmp_path / "m.npz")
    write_foreign_bag(tmp_path / "foreign.bag", graph, **bag)
    (tmp_path / "map.toml").write_text(mapping)
    cal = tmp_path / "cal.json"
    cal.write_text(
        json.dumps(
            {
                "current": {"mean": 1.0, "sd": 0.5},
                "obstacle": {"mean": 0.5, "sd": 0.25},
                "slope": {"mean": 0.05, "sd": 0.02},
            }
        )
    )
    capsys.readouterr()
    code = main(
        [
            "learn-bag",
            str(tmp_path / "foreign.bag"),
            "--model",
            str(tmp_path / "m.npz"),
            "-o",
            str(tmp_path / "m2.npz"),
            "--topics",
            str(tmp_path / "map.toml"),
            "--calibration",
            str(cal),
            "--json",
        ]
    )
    return code, capsys.readouterr()


def test_an_upside_down_imu_is_refused_with_the_setting_that_fits(tmp_path, capsys):
    """Default mounting on an upside-down IMU: every roll reads about pi; refused with one line
    naming the setting (before: every roll held, the slope half its value, nothing said)."""
    code, out = _learn_foreign(tmp_path, MAPPING, capsys, imu_upside_down=True)
    assert code == 2
    line = out.err.strip()
    assert len(line.splitlines()) == 1 and "upside_down = true" in line and "-9.8" not in line, line
    assert not (tmp_path / "m2.npz").exists()


def test_an_upside_down_imu_with_the_setting_reads_the_full_slope(tmp_path, capsys):
    code, out = _learn_foreign(tmp_path, MAPPING + "\n[imu]\nupside_down = true\n", capsys, imu_upside_down=True)
    assert code == 0, out.err
    rows = list(csv.DictReader(open(tmp_path / "m2.legs.csv")))
    for r in rows:  # |roll| + |pitch| of the quaternion: 0.02 + 0.03, not the 0.03 of pitch alone
        assert float(r["slope_rad"]) == pytest.approx(0.05, abs=1e-9)
    assert not any("IMU readings held" in n for n in json.loads(out.out)["notes"])
    # and the right-side-up bag with upside_down = true is refused the other way
    code, out = _learn_foreign(tmp_path / "b", MAPPING + "\n[imu]\nupside_down = true\n", capsys)
    assert code == 2 and "upside_down = false" in out.err


def test_held_imu_readings_are_counted_with_why(tmp_path, capsys):
    """40 readings roll 1.2 rad (beyond the 0.7 rad limit): each is held and said so in the notes."""
    code, out = _learn_foreign(tmp_path, MAPPING, capsys, imu_spikes=40)
    assert code == 0, out.err
    notes = json.loads(out.out)["notes"]
    held = [n for n in notes if "IMU readings held (roll or pitch beyond the tilt limit)" in n]
    assert len(held) == 1 and "40 IMU readings held (roll or pitch" in held[0], notes
