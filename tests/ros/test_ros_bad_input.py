"""Bad input to ``spikenav ros``: one line on stderr, exit 2, no traceback, no hang."""

from __future__ import annotations

import os
import subprocess
import time

import pytest

from spikenav.ros.ros1.topics import ROLES, TopicConfigError, default_topics, load_topics, parse_topics

from .conftest import SPIKENAV

T_CMD = 60  # seconds any bad-input command may take at most (they take ~1 s)


def _run(args, env=None, timeout=T_CMD):
    env = dict(os.environ if env is None else env)
    t0 = time.monotonic()
    p = subprocess.run(
        SPIKENAV + [str(a) for a in args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )
    return p, time.monotonic() - t0


def _one_line_error(p, *words):
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


# ---------------------------------------------------------------------- topic maps (no ROS needed)
def test_default_topics_are_the_jackals():
    t = default_topics()
    assert t.name("fix") == "/fone_gps/fix" and t.name("imu") == "/gx5/imu/data"
    assert t.name("feedback") == "feedback" and t.type_of("feedback") == "jackal_msgs/Feedback"
    assert set(t.to_dict()) == set(ROLES)


def test_topic_map_names_and_tables(tmp_path):
    f = tmp_path / "t.toml"
    f.write_text(
        '[topics]\nfix = "/gps/fix"\nscan = { name = "/front/scan", type = "sensor_msgs/LaserScan" }\n'
        'fix_local = "odometry/gps"\n[imu]\nupside_down = true\n[frame]\norigin = [33.6, -117.8]\n'
        "[robot]\ntimeout_s = 30.0\n"
    )
    t = load_topics(f)
    assert t.name("fix") == "/gps/fix" and t.name("scan") == "/front/scan" and t.name("imu") == "/gx5/imu/data"
    assert t.imu_upside_down and t.origin == (33.6, -117.8) and t.robot_config().timeout_s == 30.0


@pytest.mark.parametrize(
    "text, words",
    [
        ('[topics]\nfixx = "/gps/fix"\n', ["fixx"]),
        ('[topic]\nfix = "/gps/fix"\n', ["topic"]),
        ('[topics]\nscan = { name = "/s", typ = "x" }\n', ["typ"]),
        ('[topics]\nscan = { name = "/s", type = "sensor_msgs/PointCloud2" }\n', ["sensor_msgs/LaserScan"]),
        ('[topics]\nfix = ""\n', ["fix"]),
        ("[topics]\nfix = 3\n", ["fix"]),
        ("[imu]\nupside = true\n", ["imu"]),
        ("[frame]\norigin = [100, 0]\n", ["origin"]),
        ("[robot]\nreach = 2.0\n", ["reach"]),
        ('[topics\nfix = "/gps/fix"\n', ["TOML"]),
    ],
)
def test_topic_map_refuses(tmp_path, text, words):
    f = tmp_path / "t.toml"
    f.write_text(text)
    with pytest.raises(TopicConfigError) as e:
        load_topics(f)
    for w in words:
        assert w in str(e.value)


def test_topic_map_missing_file(tmp_path):
    with pytest.raises(TopicConfigError, match="does not exist"):
        load_topics(tmp_path / "nope.toml")
    assert parse_topics({}).names == default_topics().names


# ---------------------------------------------------------------------- command line
@pytest.mark.parametrize("n", ["0", "-3", "x"])
def test_trials_zero_or_negative(tmp_path, n):
    p, _ = _run(["ros", "run", "--model", tmp_path / "m.npz", "--out", tmp_path / "run", "--trials", n])
    _one_line_error(p, "--trials")
    assert not (tmp_path / "run").exists()


def test_without_ros_says_how_to_install(tmp_path):
    # Hide rospy behind a package that fails to import, as on a machine without ROS 1.
    shadow = tmp_path / "shadow" / "rospy"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("raise ImportError('No module named rospy')\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path / "shadow"))
    for args in (["ros", "sim"], ["ros", "run", "--model", tmp_path / "m.npz", "--out", tmp_path / "run"]):
        p, _ = _run(args, env=env)
        _one_line_error(p, "make ros", "apt-get install")
    assert not (tmp_path / "run").exists()


def test_no_master_reachable(ros, tmp_path):
    from spikenav.ros.ros1.master import free_port

    uri = f"http://127.0.0.1:{free_port()}"
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOME=str(tmp_path / "h"), ROS_LOG_DIR=str(tmp_path / "l"))
    model = _park_model(tmp_path)
    for args in (
        ["ros", "run", "--model", model, "--out", tmp_path / "run", "--wait", "2"],
        ["ros", "sim", "--duration", "5", "--wait", "2"],
    ):
        p, secs = _run(args, env=env)
        _one_line_error(p, uri)
        assert secs < 30
    assert not (tmp_path / "run").exists()


def test_unknown_topic_keys_on_the_command_line(ros, tmp_path):
    f = tmp_path / "t.toml"
    f.write_text('[topics]\ngps = "/gps/fix"\n')
    p, _ = _run(["ros", "run", "--model", _park_model(tmp_path), "--out", tmp_path / "run", "--topics", f])
    _one_line_error(p, "gps", str(f))
    p, _ = _run(["ros", "sim", "--topics", f])
    _one_line_error(p, "gps")
    assert not (tmp_path / "run").exists()


def _park_model(tmp_path):
    path = tmp_path / "park.npz"
    if not path.exists():
        p, _ = _run(["ros", "sim", "--write-model", path])
        assert p.returncode == 0, p.stderr
    return path
