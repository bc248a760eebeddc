"""The shared robot: a recorded park drive replayed through the pipeline gives the drive's own readings."""

import math

import numpy as np
import pytest

from spikenav.bench.simulator import random_walk
from spikenav.robot import RobotConfig
from spikenav.robot.drive import Readings, Robot, drive_path
from spikenav.robot.replay import measure
from spikenav.robot.status import LegStatus
from spikenav.robot.streams import ImuStream, StreamError, Streams
from spikenav.worlds import SensorFaults, make_world
from spikenav.worlds.park.recorder import StreamRecorder


def _drive(faults, trials=12, seed=2, **over):
    w = make_world("park", seed=seed, faults=SensorFaults.parse(faults), **over)
    rec = StreamRecorder(w)
    w.recorder = rec
    w.reset()
    rng = np.random.default_rng(0)
    visits = []
    for _ in range(trials):
        route = random_walk(w.graph, w.robot_node, 6, rng)
        rec.plan(route)
        visits += w.drive(route).visits
    return w, rec, visits


@pytest.mark.parametrize("faults", ["none", "harsh"])
def test_replay_gives_the_drives_readings_bit_for_bit(faults):
    w, rec, visits = _drive(faults)
    legs = measure(rec.streams(), w.robot_config, w.graph.xy)
    assert len(legs) == len(visits)
    for leg, v in zip(legs, visits):
        r = leg.reading
        assert (r.node, r.from_node, r.ticks, r.reached) == (v.node, v.from_node, v.ticks, v.reached)
        assert leg.status == (LegStatus.REACHED if v.reached else LegStatus.TIMED_OUT)
        # the same floats, not merely close ones
        assert r.obstacle_ticks == v.obstacle_ticks
        assert (r.current_mean_A == v.current_mean_A) or (math.isnan(r.current_mean_A) and math.isnan(v.current_mean_A))
        assert r.slope_sum_rad == v.slope_sum_rad
        assert leg.handled == {k: v.faults[k] for k in leg.handled}


def test_timeouts_are_recorded_and_replayed():
    # a closed waypoint cannot be reached: every leg into it times out after 45 s
    w = make_world("park", seed=1, n_pedestrians=0)
    rec = StreamRecorder(w)
    w.recorder = rec
    start = w.reset()
    nxt = int(w.graph.neighbours(start)[0])
    w.close_waypoint(nxt)
    rec.plan([start, nxt])
    d = w.drive([start, nxt])
    assert d.timed_out and d.visits[0].ticks == w.robot_config.timeout_ticks
    legs = measure(rec.streams(), w.robot_config, w.graph.xy)
    assert [leg.status for leg in legs] == [LegStatus.TIMED_OUT]
    assert legs[0].t1_ns - legs[0].t0_ns == 45 * 10**9


def test_without_intent_only_reached_waypoints_count():
    w, rec, visits = _drive("none", trials=6)
    s = rec.streams()
    s.plan = type(s.plan)()
    legs = measure(s, w.robot_config, w.graph.xy)
    assert legs and all(leg.status == LegStatus.REACHED for leg in legs)
    reached = [v.node for v in visits if v.reached]
    # every waypoint the drive reached is reached in the replay too, in order
    got = [leg.reading.node for leg in legs]
    it = iter(got)
    assert all(any(n == g for g in it) for n in reached[1:])


def test_a_plan_cut_short_abandons_the_leg():
    w, rec, _ = _drive("none", trials=2)
    s = rec.streams()
    # a second plan arrives one second into the first: the first leg is abandoned, not a timeout
    s.plan.t[1] = s.plan.t[0] + 10**9
    s.plan.t.sort()
    legs = measure(s, w.robot_config, w.graph.xy)
    assert legs[0].status == LegStatus.ABANDONED


def test_streams_out_of_order_are_refused():
    s = Streams(imu=ImuStream(t=[2, 1], roll=[0, 0], pitch=[0, 0], yaw=[0, 0]))
    with pytest.raises(StreamError, match="out of order"):
        measure(s, RobotConfig(), np.zeros((2, 2)))
    s = Streams(imu=ImuStream(t=[1, 2], roll=[0], pitch=[0, 0], yaw=[0, 0]))
    with pytest.raises(StreamError, match="field roll"):
        s.check()


class _FlatWorld:
    """A unicycle on flat open ground with constant currents: an independent little world."""

    def __init__(self, x, y, psi, blocked=False):
        self.x, self.y, self.psi, self.blocked = x, y, psi, blocked

    def sense(self):
        return Readings(imu=(0.0, 0.0, self.psi), ranges=np.full(541, np.inf, np.float32), fix=(self.x, self.y))

    def act(self, v, w):
        if not self.blocked:
            self.x += v * 0.1 * math.cos(self.psi)
            self.y += v * 0.1 * math.sin(self.psi)
        self.psi = (self.psi + w * 0.1 + math.pi) % (2 * math.pi) - math.pi
        return 2.0, 1.5, 0.0 if self.blocked else v


def test_drive_path_in_a_python_world():
    xy = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0]])
    robot = Robot(RobotConfig())
    robot.place(0.0, 0.0, math.pi / 2)
    res = drive_path(_FlatWorld(0.0, 0.0, math.pi / 2), robot, [0, 1, 2], xy)
    assert not res.timed_out and [v.node for v in res.visits] == [1, 2]
    for v in res.visits:
        assert v.current_mean_A == 1.5 and v.slope_mean_rad == 0.0 and v.obstacle_fraction == 0.0
        # about 4.1 m at 0.5 m/s plus the turn in place
        assert 8.0 < v.seconds < 20.0
    robot.place(0.0, 0.0, 0.0)
    res = drive_path(_FlatWorld(0.0, 0.0, 0.0, blocked=True), robot, [0, 1], xy)
    assert res.timed_out and res.timeout_node == 1 and res.visits[0].ticks == 450
