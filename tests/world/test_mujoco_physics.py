"""The Jackal on MuJoCo: physical checks against statics and geometry, not against our own formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the mujoco extra is not installed (pip install spikenav[mujoco])")

from spikenav.worlds.mujoco.scenes import drive_open_loop, physics, ramp_layout
from spikenav.worlds.mujoco.vehicle import Jackal
from spikenav.worlds.park.config import GRASS, PAVED

G = 9.81


@pytest.fixture(scope="module")
def flat():
    return physics(ramp_layout(0.0, GRASS))


def test_climbing_draws_the_current_the_grade_needs():
    # Statics: on a grade theta each side's motor carries half of m g sin(theta) r more torque.
    j = Jackal()
    flat = drive_open_loop(physics(ramp_layout(0.0, PAVED)), 0.5, 0.0, 8.0)
    climb = drive_open_loop(physics(ramp_layout(10.0, PAVED)), 0.5, 0.0, 8.0)
    expected = j.mass_kg * G * math.sin(math.radians(10.0)) * j.wheel_radius_m / 2 / j.torque_per_A
    assert climb["min"] > flat["min"] + 0.5
    assert climb["min"] - flat["min"] == pytest.approx(expected, rel=0.25)
    # the robot really climbed (x rose along the ramp)
    assert climb["pose"][0] > 6.0


def test_current_rises_with_speed(flat):
    cur = [drive_open_loop(flat, v, 0.0, 6.0)["min"] for v in (0.25, 0.5, 1.0, 2.0)]
    assert all(b > a for a, b in zip(cur, cur[1:])), cur
    # the no-load current is the floor: nothing draws less
    assert min(cur) > Jackal().no_load_current_A


def test_current_rises_with_turning(flat):
    straight = drive_open_loop(flat, 0.5, 0.0, 6.0)
    arc = drive_open_loop(flat, 0.5, 0.5, 6.0)
    spin = drive_open_loop(flat, 0.0, 0.5, 6.0)
    # skid steer: turning scrubs the wheels sideways, both motors together draw more
    assert arc["left"] + arc["right"] > straight["left"] + straight["right"] + 0.5
    assert spin["min"] > straight["min"] + 0.5  # the robot's reading (lower side) too, turning in place
    assert arc["yaw_rate"] > 0.2 and spin["yaw_rate"] > 0.2  # it did turn, counter-clockwise
    assert abs(straight["yaw_rate"]) < 0.02


def test_top_speed_is_the_jackals(flat):
    fast = drive_open_loop(flat, 2.0, 0.0, 6.0)
    assert fast["speed"] == pytest.approx(2.0, abs=0.1)
    # asked for more, the wheel speed limit holds it at the top speed
    assert drive_open_loop(flat, 3.0, 0.0, 6.0)["speed"] < 2.1


def test_the_robot_slows_on_a_steep_climb():
    flat = drive_open_loop(physics(ramp_layout(0.0, GRASS)), 0.5, 0.0, 8.0)
    steep = drive_open_loop(physics(ramp_layout(25.0, GRASS)), 0.5, 0.0, 8.0)
    gentle = drive_open_loop(physics(ramp_layout(8.0, GRASS)), 0.5, 0.0, 8.0)
    assert flat["speed"] == pytest.approx(0.5, abs=0.02)
    assert steep["speed"] < 0.9 * flat["speed"]
    assert steep["speed"] < gentle["speed"] < flat["speed"]


def test_imu_reads_the_ramp_grade():
    ph = physics(ramp_layout(15.0, PAVED))
    ph.place_robot((10.0, 0.0), 0.0)
    from spikenav.worlds.mujoco.sensors import quat_to_rpy

    pitches = []
    for _ in range(10):
        imu = ph.sense(0.1)[1]
        pitches.append(quat_to_rpy(imu.orientation)[1])
        ph.act(0.0, 0.0, 0.1)
    # nose up on the ramp (REP 103: pitch about +y, nose up is negative)
    assert abs(np.mean(pitches)) == pytest.approx(math.radians(15.0), abs=math.radians(1.0))
    # standing still, the accelerometer reads gravity (9.81 m/s^2 up through the body)
    acc = np.asarray(imu.linear_acceleration)
    assert np.linalg.norm(acc) == pytest.approx(G, rel=0.05)


def test_scan_sees_a_tree_at_its_distance_and_not_a_bench_behind_it():
    # tree 3 m ahead on the left, bench 1.5 m straight ahead: the bench is under the scan plane
    tree = (7.0, 1.0, 0.25)
    ph = physics(ramp_layout(0.0, PAVED), obstacles=[(*tree, True), (5.5, 0.0, 0.3, False)])
    ph.place_robot((4.0, 0.0), 0.0)
    scan = ph.sensors.scan()
    ang = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
    lidar = ph.d.site_xpos[ph.m.site("lidar").id]
    dx, dy = tree[0] - lidar[0], tree[1] - lidar[1]
    bearing = math.atan2(dy, dx)
    k = int(np.argmin(np.abs(ang - bearing)))
    assert scan.ranges[k] == pytest.approx(math.hypot(dx, dy) - tree[2], abs=0.08)
    ahead = np.abs(ang) < math.radians(10)
    assert np.all(scan.ranges[ahead] > 2.5)  # the bench 1.2 m ahead of the scanner is not seen
    assert np.isfinite(scan.ranges).sum() < 40  # flat ground, level scanner: only the tree returns


def test_ground_returns_from_the_terrain_function_match_mujoco_rays_on_the_heightfield():
    import mujoco

    from spikenav.worlds import make_world
    from spikenav.worlds.mujoco.sensors import ground_ranges

    w = make_world("mujoco", seed=3, n_pedestrians=0)
    ph = w.physics
    s = ph.sensors
    rng = np.random.default_rng(0)
    only_ground = np.array([1, 0, 0, 0, 0, 0], np.uint8)
    hits = 0
    for node in rng.choice(w.graph.n_nodes, 6, replace=False):
        x, y = w.graph.xy[node]
        p = np.array([x, y, w.height(x, y) + 0.38])
        a = rng.uniform(-math.pi, math.pi, 60)
        down = math.radians(rng.uniform(2.0, 8.0))
        vec = np.column_stack([np.cos(a) * math.cos(down), np.sin(a) * math.cos(down), np.full(60, -math.sin(down))])
        out = np.zeros(60)
        ground_ranges(s.H, s.tg, p, vec, 10.0, s._max_slope, out, s._hb)
        for k in range(60):
            ref = mujoco.mj_ray(ph.m, ph.d, p, vec[k], only_ground, 1, -1, np.zeros(1, np.int32))
            if 0 <= ref <= 10.0:
                hits += 1
                assert out[k] == pytest.approx(ref, abs=0.05 + 0.01 * ref)
            else:
                assert not out[k] <= 9.9
    assert hits > 100


def test_heightfield_matches_the_park_terrain():
    import mujoco

    from spikenav.worlds import make_world

    w = make_world("mujoco", seed=1, n_pedestrians=0)
    ph = w.physics
    rng = np.random.default_rng(1)
    xy = w.graph.xy[rng.choice(w.graph.n_nodes, 20, replace=False)] + rng.normal(0, 1.0, (20, 2))
    for x, y in xy:
        d = mujoco.mj_ray(
            ph.m,
            ph.d,
            np.array([x, y, 50.0]),
            np.array([0, 0, -1.0]),
            np.array([1, 0, 0, 0, 0, 0], np.uint8),
            1,
            ph.m.body("base").id,
            np.zeros(1, np.int32),
        )
        assert 50.0 - d == pytest.approx(w.height(x, y), abs=0.03)
