"""When each sensor stream's next message is due, from the stamps it has sent.

Under sim time the node answers a tick only once every message stamped by the tick's clock is
in: messages of one tick travel on separate connections, so ``/clock`` may arrive before them.
A stream's schedule is read from its recent gaps. Until they span a control tick (a stream that
sends a burst of messages within each tick shows only its short in-burst gaps at first), its next
message is guessed due its longest gap so far after its newest (one tick with no gap yet), and
waited for only briefly: the rest of a first burst is waited for, and a burst sent only after the
node's command (driver feedback) costs one short wait. A guess that runs out is doubled, not taken
for a silent stream: a slower stream (a 5 Hz GPS) then costs one short wait at the start, and its
next message is still waited for.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

__all__ = ["GAP_HISTORY", "MAX_GUESS_TICKS", "StreamSchedule"]

#: Gaps of a stream remembered to know when its next message is due (more than a tick's burst).
GAP_HISTORY = 32
#: A stream whose guessed gap has grown past this many ticks without a message is read as silent.
MAX_GUESS_TICKS = 8


@dataclass
class StreamSchedule:
    """Newest stamp and recent gaps (ns) per stream, and the streams read as silent.

    Not thread-safe: its owner holds a lock around every call.

    Examples
    --------
    A 10 Hz stream that has sent two messages is due again 0.1 s after the newest:

    >>> from spikenav.ros.ros1.schedule import StreamSchedule
    >>> s = StreamSchedule(roles=("imu", "fix"))
    >>> s.heard("imu", 0)
    >>> s.heard("imu", 100_000_000)
    >>> s.due(150_000_000, tick_ns=100_000_000)
    ([], [])
    >>> s.due(200_000_000, tick_ns=100_000_000)
    (['imu'], [])

    A stream not heard yet, or with one message so far, is due one tick after, as a guess:

    >>> s.due(250_000_000, tick_ns=100_000_000)
    (['imu'], ['fix'])
    >>> s.heard("fix", 200_000_000)
    >>> s.due(300_000_000, tick_ns=100_000_000)
    (['imu'], ['fix'])

    The guess ran out (a 5 Hz fix): the fix is next due two ticks after its newest:

    >>> s.widen(["fix"])
    >>> s.due(300_000_000, tick_ns=100_000_000), s.due(400_000_000, tick_ns=100_000_000)
    ((['imu'], []), (['imu'], ['fix']))
    """

    #: The streams waited for (the measured ones; a latched or header-less topic is not).
    roles: tuple[str, ...] = ("scan", "feedback", "imu", "fix", "odometry")
    newest: dict[str, int] = field(default_factory=dict)
    gaps: dict[str, collections.deque[int]] = field(default_factory=dict)
    #: Streams whose wait ran out: not waited for again until they send.
    silent: set[str] = field(default_factory=set)
    #: Robot time (ns) of the first wait: a stream not heard by a tick after it is guessed due.
    since_ns: int | None = None
    #: Per stream with no known schedule: its guessed gap, in control ticks.
    guess: dict[str, int] = field(default_factory=dict)

    def heard(self, role: str, stamp_ns: int) -> None:
        """A message of ``role`` stamped ``stamp_ns`` came in."""
        last = self.newest.get(role)
        if last is not None and stamp_ns > last:
            self.gaps.setdefault(role, collections.deque(maxlen=GAP_HISTORY)).append(stamp_ns - last)
        elif last is not None:  # the same stamp again, or time went back: the schedule is unknown
            self.gaps.pop(role, None)
        self.newest[role] = stamp_ns
        self.silent.discard(role)
        self.guess.pop(role, None)

    def due(self, by_ns: int, tick_ns: int) -> tuple[list[str], list[str]]:
        """Streams of :attr:`roles` with a message due by ``by_ns`` that has not come: (schedule known, guessed).

        A schedule is known once the remembered gaps span at least one control tick (``tick_ns``);
        a stream's next message is then due its longest recent gap after its newest. Until then it
        is guessed due its longest gap so far after its newest (the rest of a first burst), or a
        tick after it with no gap yet; a stream never heard is guessed due a tick after the first
        call. Each guess is times its :attr:`guess` factor.
        """
        if self.since_ns is None:
            self.since_ns = by_ns
        known, guessed = [], []
        for role in self.roles:
            if role in self.silent:
                continue
            t, gaps = self.newest.get(role), self.gaps.get(role)
            if gaps and sum(gaps) >= tick_ns:
                if t is not None and t + max(gaps) <= by_ns:
                    known.append(role)
            elif t is None:
                if self.since_ns + self.guess.get(role, 1) * tick_ns <= by_ns:
                    guessed.append(role)
            elif t + self.guess.get(role, 1) * (max(gaps) if gaps else tick_ns) <= by_ns:
                guessed.append(role)
        return known, guessed

    def widen(self, roles) -> None:
        """The wait for ``roles``, guessed due, ran out: double their guessed gaps (past
        :data:`MAX_GUESS_TICKS`, read them as silent until they send).
        """
        for role in roles:
            self.guess[role] = 2 * self.guess.get(role, 1)
            if self.guess[role] > MAX_GUESS_TICKS:
                self.silent.add(role)
