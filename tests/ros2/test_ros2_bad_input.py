"""Bad input to ``spikenav ros2``: one line naming what is wrong, exit 2, the run directory left resumable."""

from __future__ import annotations

import threading
import time

import pytest

from .procs import calibration_file


@pytest.fixture(scope="module")
def park(cyclone, tmp_path_factory):
    from spikenav.ros.ros1.simworld import SimWorld

    d = tmp_path_factory.mktemp("park")
    SimWorld("park", 0).start_model().save(d / "park.npz")
    return {"model": d / "park.npz", "calibration": calibration_file(d)}


def _in_process(args, capsys) -> str:
    """Run ``spikenav ARGS`` in this process; its one line of error (exit 2 asserted)."""
    from spikenav.cli.main import main

    assert main([str(a) for a in args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("spikenav ros2: error: "), err
    return err[0]


def _one_line_exit_2(proc, timeout: float = 120) -> str:
    assert proc.wait(timeout) == 2, proc.stderr()
    lines = [ln for ln in proc.stderr().splitlines() if ln.startswith("spikenav")]
    assert len(lines) == 1 and "Traceback" not in proc.stderr(), proc.stderr()
    return lines[0]


class Publisher:
    """A participant publishing ``(name, message)`` pairs at 20 Hz until closed."""

    def __init__(self, items, namespace: str = ""):
        from spikenav.ros.ros2 import dds

        self.bus = dds.Bus(namespace)
        self.items = [(self.bus.writer(name, type(msg), dds.SENSOR), msg) for name, msg in items]
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            for w, m in self.items:
                w.write(m)
            time.sleep(0.05)

    def close(self):
        self.stop.set()
        self.thread.join(5)


def _run_args(park, run, *extra):
    return [
        "ros2",
        "run",
        "--model",
        park["model"],
        "--out",
        run,
        "--calibration",
        park["calibration"],
        "--trials",
        "1",
        *extra,
    ]


def test_no_participant_on_the_domain(park, dds_env, capsys, tmp_path):
    run = tmp_path / "run"
    line = _in_process(_run_args(park, run, "--wait", "2"), capsys)
    assert f"no DDS participant found on domain {dds_env['ROS_DOMAIN_ID']}" in line and "ROS_DOMAIN_ID" in line
    assert not run.exists()  # nothing half-made: the same command starts the run later


def test_a_topic_published_with_another_type_names_both_types(park, dds_env, capsys, tmp_path):
    from spikenav.ros.ros2 import msgs

    pub = Publisher([("sensors/imu_0/data", msgs.LaserScan()), ("sensors/lidar2d_0/scan", msgs.LaserScan())])
    try:
        line = _in_process(_run_args(park, tmp_path / "run", "--wait", "10"), capsys)
    finally:
        pub.close()
    assert "/sensors/imu_0/data is published as sensor_msgs/msg/LaserScan" in line
    assert "sensor_msgs::msg::dds_::LaserScan_" in line and "must be sensor_msgs/msg/Imu" in line


def test_missing_transform_is_named(park, dds_env, capsys, tmp_path):
    from spikenav.ros.ros2 import msgs

    (tmp_path / "tf.toml").write_text('[pose]\nsource = "tf"\n')
    odom = msgs.TFMessage(
        transforms=[msgs.TransformStamped(header=msgs.Header(frame_id="odom"), child_frame_id="base_link")]
    )
    pub = Publisher([("sensors/imu_0/data", msgs.Imu()), ("sensors/lidar2d_0/scan", msgs.LaserScan()), ("tf", odom)])
    try:
        line = _in_process(_run_args(park, tmp_path / "run", "--wait", "4", "--topics", tmp_path / "tf.toml"), capsys)
    finally:
        pub.close()
    assert "no transform map -> ... -> odom" in line and "parent of frame 'odom'" in line
    assert "known: odom -> base_link" in line


def test_no_network_interface(park, dds_env, spawn, tmp_path):
    uri = (
        '<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="10.254.254.254"/>'
        "</Interfaces></General></Domain></CycloneDDS>"
    )
    line = _one_line_exit_2(spawn(_run_args(park, tmp_path / "run", "--wait", "2"), {**dds_env, "CYCLONEDDS_URI": uri}))
    assert "no usable network interface" in line and "CYCLONEDDS_URI" in line


def test_silent_amcl_is_named(park, dds_env, capsys, tmp_path):
    from spikenav.ros.ros2 import msgs

    (tmp_path / "amcl.toml").write_text('[pose]\nsource = "amcl"\n')
    pub = Publisher([("sensors/imu_0/data", msgs.Imu()), ("sensors/lidar2d_0/scan", msgs.LaserScan())])
    try:
        line = _in_process(_run_args(park, tmp_path / "run", "--wait", "4", "--topics", tmp_path / "amcl.toml"), capsys)
    finally:
        pub.close()
    assert "no pose on /amcl_pose (geometry_msgs/msg/PoseWithCovarianceStamped" in line


@pytest.mark.parametrize(
    "extra, text, env, words",
    [
        (["--namespace", "a b"], None, {}, "namespace 'a b' is not a ROS 2 namespace"),
        ([], '[topics]\nodom = "x"\n', {}, "unknown topic role(s) odom"),
        (
            [],
            '[topics]\ncmd_vel = { name = "cmd_vel", type = "geometry_msgs/Pose" }\n',
            {},
            "cmd_vel must be of type geometry_msgs/msg/TwistStamped or geometry_msgs/msg/Twist",
        ),
        ([], '[pose]\nsource = "wifi"\n', {}, "pose.source must be one of gps, tf, amcl"),
        ([], None, {"ROS_DOMAIN_ID": "500"}, "ROS_DOMAIN_ID='500' is not a domain id"),
    ],
)
def test_bad_options_and_topic_maps(park, dds_env, monkeypatch, capsys, tmp_path, extra, text, env, words):
    """In process (these fail before DDS starts): one line, exit 2, no run directory."""
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    if text is not None:
        (tmp_path / "t.toml").write_text(text)
        extra = [*extra, "--topics", str(tmp_path / "t.toml")]
    assert words in _in_process(_run_args(park, tmp_path / "run", *extra), capsys)
    assert not (tmp_path / "run").exists()


def test_sim_bad_namespace(cyclone, dds_env, capsys):
    assert "namespace '9x' is not a ROS 2 namespace" in _in_process(["ros2", "sim", "--namespace", "9x"], capsys)


def test_clearpath_topic_map_is_complete(cyclone):
    from spikenav.ros.ros2.topics import ROLES, clearpath_file, load_ros2_topics, parse_ros2_topics

    t = load_ros2_topics(clearpath_file())
    assert t.to_dict() == parse_ros2_topics({}).to_dict()  # the file spells out the defaults
    assert t.type_of("cmd_vel") == "geometry_msgs/msg/TwistStamped"
    assert t.type_of("feedback") == "clearpath_platform_msgs/msg/Feedback"
    assert set(t.names) == set(ROLES)
