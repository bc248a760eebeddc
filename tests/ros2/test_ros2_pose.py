"""The pose sources: TF chains composed as scipy composes rotations; AMCL poses and fixes placed."""

from __future__ import annotations

import math

import numpy as np
import pytest


def _tf(parent, child, t, q, static=False, sec=0):
    from spikenav.ros.ros2 import msgs

    return msgs.TFMessage(
        transforms=[
            msgs.TransformStamped(
                header=msgs.Header(stamp=msgs.Time(sec=sec), frame_id=parent),
                child_frame_id=child,
                transform=msgs.Transform(translation=msgs.Vector3(*t), rotation=msgs.Quaternion(*q)),
            )
        ]
    )


def test_chain_equals_scipy_composition(cyclone):
    from scipy.spatial.transform import Rotation as R

    from spikenav.ros.ros2.tf import TfBuffer

    rng = np.random.default_rng(5)
    buf = TfBuffer()
    frames = ["map", "odom", "base_footprint", "base_link"]
    pose_t, pose_r = np.zeros(3), R.identity()
    for k, (parent, child) in enumerate(zip(frames, frames[1:])):
        t = rng.normal(size=3) * 3
        r = R.from_euler("zyx", [rng.uniform(-3, 3), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)])
        buf.add(_tf(parent, child, t, r.as_quat(), static=k == 0, sec=10 + k), static=k == 0)
        pose_t, pose_r = pose_t + pose_r.apply(t), pose_r * r  # parent <- child, left to right
    x, y, yaw, stamp = buf.pose("map", "base_link")
    assert x == pytest.approx(pose_t[0], abs=1e-9) and y == pytest.approx(pose_t[1], abs=1e-9)
    fwd = pose_r.apply([1.0, 0.0, 0.0])
    assert yaw == pytest.approx(math.atan2(fwd[1], fwd[0]), abs=1e-9)  # heading of the robot's x axis
    assert yaw == pytest.approx(pose_r.as_euler("ZYX")[0], abs=1e-9)  # ROS's yaw: intrinsic Z-Y-X
    assert stamp == 11 * 10**9  # the oldest dynamic transform of the chain (map -> odom is static)


def test_missing_and_looping_transforms_are_named(cyclone):
    from spikenav.ros.ros2.tf import MissingTransformError, TfBuffer

    buf = TfBuffer()
    with pytest.raises(MissingTransformError, match="no transform map -> base_link.*no transform received"):
        buf.pose("map", "base_link")
    buf.add(_tf("odom", "base_link", (1, 2, 0), (0, 0, 0, 1)), static=False)
    with pytest.raises(MissingTransformError, match=r"map -> \.\.\. -> odom.*known: odom -> base_link"):
        buf.pose("map", "base_link")
    buf.add(_tf("base_link", "odom", (0, 0, 0), (0, 0, 0, 1)), static=False)
    with pytest.raises(MissingTransformError, match="loop"):
        buf.pose("map", "base_link")


def test_unusable_transforms_are_ignored(cyclone):
    from spikenav.ros.ros2.tf import TfBuffer

    buf = TfBuffer()
    assert buf.add(_tf("map", "odom", (math.nan, 0, 0), (0, 0, 0, 1)), static=True) == set()
    assert buf.add(_tf("map", "odom", (0, 0, 0), (0, 0, 0, 0)), static=True) == set()
    assert buf.add(_tf("map", "odom", (1, 0, 0), (0, 0, 0, 2)), static=True) == {"odom"}  # normalised
    assert buf.pose("map", "odom")[:3] == (1.0, 0.0, 0.0)


def test_locate_reads_each_pose_source(cyclone):
    from spikenav.core.graph import enu_to_geodetic
    from spikenav.ros.ros2 import msgs
    from spikenav.ros.ros2.link import MapPose, Ros2Link
    from spikenav.ros.ros2.topics import parse_ros2_topics

    link = Ros2Link(parse_ros2_topics({"pose": {"source": "amcl"}}), 1.0, print)
    assert link.needs_origin is False
    amcl = msgs.PoseWithCovarianceStamped()
    amcl.pose.pose.position.x, amcl.pose.pose.position.y = 3.5, -2.25
    assert link.locate(amcl, None) == (3.5, -2.25)
    assert link.locate(MapPose(msgs.Header(), 1.0, 2.0, 0.0), None) == (1.0, 2.0)
    origin = (33.6, -117.8)
    lat, lon = enu_to_geodetic(np.array([[10.0, 20.0]]), origin)[0]
    fix = msgs.NavSatFix(latitude=float(lat), longitude=float(lon))
    assert link.locate(fix, origin) == pytest.approx((10.0, 20.0), abs=1e-6)
    assert Ros2Link(parse_ros2_topics({}), 1.0, print).needs_origin is True
