"""Sensor faults in the simulator: injected from the world's stream, caught by the robot's guards."""

import math

import numpy as np
import pytest

from spikenav.core.errors import SpikenavError
from spikenav.worlds import COUNTERS, FAULT_KINDS, FaultConfigError, SensorFaults, make_world
from spikenav.worlds.park import kernels as park_kernels

#: Which guard answers which fault kind.
HANDLER = {
    "gps_dropout": "gps_held",
    "gps_jump": "gps_rejected",
    "imu_spike": "imu_held",
    "lidar_missing": "lidar_held",
    "lidar_zero": "lidar_held",
    "current_spike": "current_held",
}


def random_drives(world, n_routes=12, steps=6, seed=1):
    """Drive random routes; return the visits, the estimate error at each leg's end, and the drives."""
    rng = np.random.default_rng(seed)
    visits, errors, drives = [], [], []
    for _ in range(n_routes):
        route = [world.robot_node]
        for _ in range(steps):
            nb = world.graph.neighbours(route[-1])
            route.append(int(nb[rng.integers(len(nb))]))
        d = world.drive(route)
        drives.append(d)
        visits += d.visits
        x, y, _ = world.robot_pose
        ex, ey = world.position_estimate
        assert math.isfinite(ex) and math.isfinite(ey)
        errors.append(math.hypot(ex - x, ey - y))
    return visits, np.array(errors), drives


def totals(visits):
    out = dict.fromkeys(COUNTERS, 0)
    for v in visits:
        for k, c in v.faults.items():
            out[k] += c
    return out


def test_parse_presets_items_and_errors():
    assert not SensorFaults.parse(None).enabled and SensorFaults.parse("none") == SensorFaults()
    f = SensorFaults.parse("gps_dropout=0.1, imu_spike=0.05,gps_jump_m=20")
    assert (f.gps_dropout, f.imu_spike, f.gps_jump_m, f.lidar_zero) == (0.1, 0.05, 20.0, 0.0)
    assert SensorFaults.from_dict(f.to_dict()) == f
    assert f.to_dict() == {"gps_dropout": 0.1, "imu_spike": 0.05, "gps_jump_m": 20.0}
    mild = SensorFaults.parse("mild,gps_jump=0.3")
    assert mild.gps_jump == 0.3 and mild.imu_spike == 0.02
    assert all(getattr(SensorFaults.parse("all=0.2"), k) == 0.2 for k in FAULT_KINDS)
    for bad in (
        "gps_dropout=1.5",
        "gps_dropout=-0.1",
        "nope=0.1",
        "gps_jump=x",
        "stormy",
        "gps_jump_m=0",
        "gps_dropout=nan",
        "all=0.6",
    ):
        with pytest.raises(FaultConfigError):
            SensorFaults.parse(bad)
    assert issubclass(FaultConfigError, SpikenavError)
    with pytest.raises(FaultConfigError):
        SensorFaults(imu_spike=True)


def test_guards_never_fire_on_good_readings():
    world = make_world("park", seed=7)
    visits, errors, _ = random_drives(world, n_routes=15)
    assert all(v == 0 for v in totals(visits).values())
    # The estimate is as good as the GPS (sd 0.6 m per axis) makes it.
    assert errors.mean() < 1.5


@pytest.mark.parametrize("kind", FAULT_KINDS + ("all",))
def test_each_fault_is_injected_caught_and_keeps_the_robot_working(kind):
    rate = 0.1 if kind == "all" else 0.25
    faults = SensorFaults.parse(f"{kind}={rate}")
    world = make_world("park", seed=7, faults=faults)
    visits, errors, drives = random_drives(world)
    counts = totals(visits)
    kinds = FAULT_KINDS if kind == "all" else (kind,)
    for k in FAULT_KINDS:
        assert (counts[k] > 0) == (k in kinds), (k, counts)
    # Every bad reading was caught by its guard (the magnitudes are beyond any good reading).
    handled = {h: sum(counts[k] for k in kinds if HANDLER[k] == h) for h in set(HANDLER.values())}
    for h, n in handled.items():
        if h == "imu_held":
            # The IMU reports a quaternion: a pitch spike past 90 degrees reads back as the same
            # orientation with roll and yaw flipped by pi, so one spike may be up to three bad values.
            assert n <= counts[h] <= n + 2 * counts["imu_spike"] // 100 + 3, (h, counts)
        else:
            assert counts[h] == n, (h, counts)
    # No non-finite measure leaves the simulator, and the robot still gets where it goes.
    for v in visits:
        for attr in ("seconds", "current_mean_A", "charge_As", "obstacle_fraction", "slope_mean_rad", "slope_sum_rad"):
            assert math.isfinite(getattr(v, attr)), (attr, v)
        assert 0.0 <= v.current_mean_A <= world.config.current_limit_A
        assert v.slope_mean_rad <= 2 * world.config.imu_tilt_limit_rad
    reached = np.mean([v.reached for v in visits])
    assert reached > 0.9, reached
    # GPS faults do not drag the estimate off: a 15 m jump blended in would move it by 3 m.
    assert errors.mean() < 1.5 and errors.max() < 4.0, errors
    assert sum(d.fault_counts()[kinds[0]] for d in drives) == counts[kinds[0]]


def test_unguarded_jumps_would_have_moved_the_estimate():
    """The GPS gate is what keeps the estimate: with it opened wide, the same jumps drag it off."""
    faults = SensorFaults(gps_jump=0.25)
    guarded = make_world("park", seed=7, faults=faults)
    opened = make_world("park", seed=7, faults=faults, gps_gate_m=1e6)
    _, err_guarded, _ = random_drives(guarded)
    _, err_opened, _ = random_drives(opened)
    assert err_opened.mean() > 2 * err_guarded.mean()


def test_timeouts_stay_clean_when_the_lidar_is_dead():
    # Every scan missing: the robot keeps its last verdict and still ends each leg (reached or 45 s timeout).
    world = make_world("park", seed=3, faults=SensorFaults(lidar_missing=1.0))
    visits, _, drives = random_drives(world, n_routes=4)
    assert all(v.ticks <= round(world.config.timeout_s / world.config.dt_s) for v in visits)
    assert all(v.faults["lidar_held"] == v.ticks for v in visits)
    assert all(d.end_node >= 0 for d in drives)


def test_same_seed_same_faults_and_state_round_trip():
    faults = SensorFaults.parse("harsh")
    a, b = make_world("park", seed=4, faults=faults), make_world("park", seed=4, faults=faults)
    va, _, _ = random_drives(a, n_routes=3)
    vb, _, _ = random_drives(b, n_routes=3)
    assert [v.to_dict() for v in va] == [v.to_dict() for v in vb]
    # Resume mid-run from a state dict: the faulted continuation is identical.
    state = a.state_dict()
    c = make_world("park", seed=4, faults=faults)
    c.load_state_dict(state)
    wa, _, _ = random_drives(a, n_routes=3, seed=9)
    wc, _, _ = random_drives(c, n_routes=3, seed=9)
    assert [v.to_dict() for v in wa] == [v.to_dict() for v in wc]
    with pytest.raises(SpikenavError, match="faults"):
        make_world("park", seed=4).load_state_dict(state)


def test_version_1_world_states_still_load():
    a = make_world("park", seed=4)
    random_drives(a, n_routes=2)
    state = a.state_dict()
    old = dict(state, version=1, robot=state["robot"][: park_kernels.N_STATE_V1])
    old.pop("faults")
    new_fields = ("gps_gate_m", "imu_tilt_limit_rad", "imu_heading_gate_rad", "current_limit_A")
    old["config"] = {k: v for k, v in state["config"].items() if k not in new_fields}
    b = make_world("park", seed=4)
    b.load_state_dict(old)
    assert b.robot_pose == a.robot_pose and b.position_estimate == a.position_estimate
    va, _, _ = random_drives(a, n_routes=2, seed=5)
    vb, _, _ = random_drives(b, n_routes=2, seed=5)
    assert [v.to_dict() for v in va] == [v.to_dict() for v in vb]
