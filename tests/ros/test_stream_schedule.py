"""When the node waits for a sensor message under sim time: the streams of ``spikenav ros sim``,
replayed tick by tick against the schedule, must be waited for exactly when a message stamped by
the tick's clock has not arrived, and never for a message the simulator sends only later."""

import pytest

from spikenav.ros.ros1.schedule import MAX_GUESS_TICKS, StreamSchedule

TICK = 100_000_000  # ns, the 10 Hz control tick


def sim_stamps(role: str, k: int, per_tick: int) -> list[int]:
    """Stamps of ``role``'s messages sent during tick ``k`` (ros1.simworld's placement): sensors
    at and before the tick's end, motion messages in the first half of the next tick (sent after
    the command, so before the next tick's clock)."""
    end = (k + 1) * TICK
    if role == "imu":
        return [end - (per_tick - 1 - j) * (TICK // (2 * per_tick)) for j in range(per_tick)]
    if role == "feedback":
        return [end + (j + 1) * (TICK // (4 * per_tick)) for j in range(per_tick)]
    if role == "fix":  # every second tick (5 Hz)
        return [end] if k % 2 == 1 else []
    return [end]


@pytest.mark.parametrize("per_tick", [1, 5, 10])
def test_waits_for_every_message_stamped_by_the_clock_and_no_other(per_tick):
    """At each tick's clock the messages of the last tick have not arrived yet (the worst order):
    the schedule never asks for a message not sent yet, and from the second tick on asks for every
    one late (at the first clock, the node has waited for each sensor's first message instead)."""
    s = StreamSchedule(roles=("imu", "feedback", "fix", "scan"))
    stamps = sorted((t, r) for k in range(40) for r in s.roles for t in sim_stamps(r, k, per_tick))
    guessed_waits = 0
    for k in range(30):
        clock = (k + 1) * TICK
        late = {r for t, r in stamps if clock - TICK < t <= clock}
        for t, r in stamps:
            if t <= clock - TICK and t > s.newest.get(r, -1):
                s.heard(r, t)
        known, guessed = s.due(clock + 1000, TICK)
        assert set(known) <= late, (k, known, late)  # never waits for a message not sent
        if k >= 1:  # after the first tick's clock every late message is waited for, known or guessed
            assert late <= set(known) | set(guessed), (k, known, guessed, late)
        if k >= 5:  # by now every schedule is known
            assert set(known) == late and not guessed, (k, known, guessed, late)
        if set(guessed) - late:
            guessed_waits += 1
            s.widen(set(guessed) - late)  # a guess with nothing sent runs out
    assert guessed_waits <= 2  # the start's guesses cost a few short waits, not one per tick


@pytest.mark.parametrize("per_tick", [1, 5, 10])
def test_in_order_nothing_is_waited_for_past_the_start(per_tick):
    """Every message sent by a tick's clock is in (the usual order): no known schedule asks for
    anything, and the guesses that run out (a burst sent after the command, a 5 Hz fix) are a few
    short waits at the start, none later."""
    s = StreamSchedule(roles=("imu", "feedback", "fix", "scan"))
    stamps = sorted((t, r) for k in range(40) for r in s.roles for t in sim_stamps(r, k, per_tick))
    ran_out = []
    for k in range(30):
        clock = (k + 1) * TICK
        for t, r in stamps:
            if t <= clock and t > s.newest.get(r, -1):
                s.heard(r, t)
        known, guessed = s.due(clock + 1000, TICK)
        assert known == [], (k, known)
        if guessed:
            ran_out.append((k, sorted(guessed)))
            s.widen(guessed)
    assert all(k <= 3 for k, _ in ran_out) and len(ran_out) <= 3, ran_out


def test_the_rest_of_a_first_burst_is_waited_for():
    s = StreamSchedule(roles=("imu",))
    s.due(0, TICK)
    for j in range(3):  # 3 of the 10 messages of the first tick's 100 Hz burst are in
        s.heard("imu", 55_000_000 + j * 5_000_000)
    assert s.due(TICK + 1000, TICK) == ([], ["imu"])
    for j in range(3, 10):
        s.heard("imu", 55_000_000 + j * 5_000_000)
    assert s.due(TICK + 1000, TICK) == ([], [])


def test_a_dead_stream_is_read_as_silent_after_a_few_guesses_and_again_heard_when_it_sends():
    s = StreamSchedule(roles=("odometry",))
    assert s.due(0, TICK) == ([], [])
    for k in range(1, 10):
        known, guessed = s.due(k * TICK, TICK)
        if guessed:
            s.widen(guessed)
    assert "odometry" in s.silent and s.guess["odometry"] > MAX_GUESS_TICKS
    s.heard("odometry", 10 * TICK)
    s.heard("odometry", 11 * TICK)
    assert "odometry" not in s.silent
    assert s.due(12 * TICK, TICK) == (["odometry"], [])


def test_time_going_back_forgets_the_schedule():
    s = StreamSchedule(roles=("scan",))
    for k in range(4):
        s.heard("scan", k * TICK)
    assert s.due(4 * TICK, TICK) == (["scan"], [])
    s.heard("scan", TICK)  # the clock was set back
    assert s.due(int(1.5 * TICK), TICK) == ([], [])
    assert s.due(2 * TICK, TICK) == ([], ["scan"])
