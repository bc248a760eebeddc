"""One LegStatus for the simulator, the replay of recordings and the live node.

The live pipeline closed a leg replaced by a new plan with the integer 0, which meant
``GOING`` in its own constants and ``ABANDONED`` in the replay's, and the ROS world booked every
status other than reached as a timeout: an abandoned leg taught blocked = 10, where learn-bag,
replaying the same inputs, learned nothing from it. These tests pin the shared meaning.
"""

from __future__ import annotations

import numpy as np

from spikenav.robot.legs import DriveResult, LegReading
from spikenav.robot.params import RobotConfig
from spikenav.robot.replay import measure
from spikenav.robot.status import LegStatus
from spikenav.robot.streams import K_CMD, K_PLAN, K_POSE, CmdStream, PlanStream, PoseStream, Streams
from spikenav.ros.ros1.pipeline import LivePipeline

XY = np.array([[0.0, 0.0], [6.0, 0.0], [12.0, 0.0]])


def _drive_and_replace_the_plan():
    items = []
    pipe = LivePipeline(RobotConfig(), XY, (0.0, 0.0), record=lambda kind, t, item: items.append((kind, t, item)))
    pipe.place(0.0, 0.0, 0.0, 0)
    pipe.start_plan([0, 1, 2])
    dt = pipe.dt_ns
    for k in range(1, 6):
        pipe.tick(k * dt)
    pipe.start_plan([1, 2])  # a new plan long before the 45 s timeout
    for k in range(6, 9):
        pipe.tick(k * dt)
    return pipe, items


def _streams(items) -> Streams:
    pose = [(t, *it) for kind, t, it in items if kind == K_POSE]
    cmd = [(t, *it) for kind, t, it in items if kind == K_CMD]
    plans = [(t, it) for kind, t, it in items if kind == K_PLAN]
    offsets = np.cumsum([0] + [len(p) for _t, p in plans])
    return Streams(
        pose=PoseStream(
            t=[p[0] for p in pose], x=[p[1] for p in pose], y=[p[2] for p in pose], yaw=[p[3] for p in pose]
        ),
        cmd=CmdStream(t=[c[0] for c in cmd], v=[c[1] for c in cmd], w=[c[2] for c in cmd]),
        plan=PlanStream(t=[t for t, _p in plans], offsets=offsets, nodes=[n for _t, p in plans for n in p]),
    )


def test_a_replaced_plan_abandons_its_leg_live_and_in_the_replay_alike():
    pipe, items = _drive_and_replace_the_plan()
    live = [e.status for e in pipe.ended]
    assert live == [LegStatus.ABANDONED]
    replayed = [leg.status for leg in measure(_streams(items), RobotConfig(), XY, intent=True)]
    assert replayed[:1] == live  # the recording of the live inputs says the same
    assert all(isinstance(s, LegStatus) for s in replayed)


def test_an_abandoned_or_sensor_lost_leg_is_not_a_timeout():
    pipe, _items = _drive_and_replace_the_plan()
    res = DriveResult()
    for end in pipe.ended:
        res.add_leg(end.reading, end.status)
    assert not res.timed_out and res.timeout_node is None and res.visits == []
    assert res.fault_counts() == {"legs_abandoned": 1}
    lost = LegReading(2, 1, 3.0, 30, 1.0, 3.0, 0, 0.0, 0.1, 3.0, 30, False)
    res.add_leg(lost, LegStatus.SENSOR_LOST)
    assert not res.timed_out and res.fault_counts()["legs_sensor_lost"] == 1
    res.add_leg(lost, LegStatus.TIMED_OUT)
    assert res.timed_out and res.timeout_node == 2 and res.visits == [lost]


def test_status_values_are_the_kernels_integers():
    from spikenav.robot import status

    assert (status.KERNEL_TIMED_OUT, status.KERNEL_GOING, status.KERNEL_REACHED, status.KERNEL_ABANDONED) == (
        LegStatus.TIMED_OUT,
        LegStatus.GOING,
        LegStatus.REACHED,
        LegStatus.ABANDONED,
    )
    assert all(
        type(v) is int
        for v in (status.KERNEL_TIMED_OUT, status.KERNEL_GOING, status.KERNEL_REACHED, status.KERNEL_ABANDONED)
    )  # what numba can store and return
    assert len({s.value for s in LegStatus}) == len(LegStatus)  # no value means two things
    assert [s for s in LegStatus if s.teaches] == [LegStatus.TIMED_OUT, LegStatus.REACHED]
