"""The settings of ``spikenav ros sim`` (:class:`SimOptions`), parsed from its command line."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from spikenav.core.errors import SpikenavError
from spikenav.ros.ros1.topics import SIM_ROLES, TopicMap, load_topics


class SimOptionError(SpikenavError, ValueError):
    """A ``spikenav ros sim`` option that cannot be used."""


def _parse_silence(items) -> dict[str, tuple[float, float]]:
    """``ROLE@T`` (silent from sim second T on) or ``ROLE@T+D`` (for D seconds): role -> (from, until)."""
    out = {}
    for item in items:
        role, _, when = item.partition("@")
        if role not in SIM_ROLES or not when:
            raise SimOptionError(
                f"--silence takes ROLE@T or ROLE@T+D with ROLE one of {', '.join(SIM_ROLES)}, got {item!r}"
            )
        start, plus, dur = when.partition("+")
        try:
            t0 = float(start)
            t1 = t0 + float(dur) if plus else math.inf
        except ValueError:
            raise SimOptionError(f"--silence {item!r}: T and D must be numbers of sim seconds") from None
        if not (t0 >= 0 and t1 > t0):
            raise SimOptionError(f"--silence {item!r}: need T >= 0 and D > 0")
        out[role] = (t0, t1)
    return out


def _parse_rates(text) -> dict[str, int]:
    out: dict[str, int] = {}
    if not text:
        return out
    for item in text.split(","):
        role, _, n = item.partition("=")
        if role not in ("imu", "feedback", "odometry"):
            raise SimOptionError(f"--rates takes imu, feedback, odometry, got {role!r}")
        try:
            out[role] = int(n)
        except ValueError:
            raise SimOptionError(f"--rates {item!r}: N must be an integer") from None
        if not 1 <= out[role] <= 100:
            raise SimOptionError(f"--rates {item!r}: N must be between 1 and 100 messages per tick")
    return out


def _parse_jumps(items) -> list[tuple[float, float]]:
    out = []
    for item in items:
        try:
            t, s = (float(v) for v in item.split(":"))
        except ValueError:
            raise SimOptionError(f"--time-jump takes T:S (sim seconds), got {item!r}") from None
        if not (t >= 0 and s > 0):
            raise SimOptionError(f"--time-jump {item!r}: need T >= 0 and S > 0")
        out.append((t, s))
    return sorted(out)


@dataclass
class SimOptions:
    """Settings of ``spikenav ros sim`` (see its ``--help``).

    Examples
    --------
    >>> from spikenav.ros.ros1 import SimOptions
    >>> opts = SimOptions(world="park", seed=3, duration=60.0)
    >>> opts.topics.name("cmd_vel")
    'cmd_vel'
    """

    world: str = "park"
    seed: int = 0
    topics: TopicMap = field(default_factory=lambda: load_topics(None))
    record: str | None = None
    realtime: float | None = None
    faults: str | None = None
    silence: dict = field(default_factory=dict)
    time_jumps: list = field(default_factory=list)
    write_model: str | None = None
    duration: float | None = None
    strict: bool = False
    wait_s: float = 15.0
    rates: dict = field(default_factory=dict)

    @classmethod
    def from_args(cls, args) -> SimOptions:
        """The options of `spikenav ros sim` from its parsed arguments."""
        return cls(
            world=args.world,
            seed=args.seed,
            topics=load_topics(args.topics),
            record=args.record,
            realtime=args.realtime,
            faults=args.faults,
            silence=_parse_silence(args.silence),
            time_jumps=_parse_jumps(args.time_jump),
            write_model=args.write_model,
            duration=args.duration,
            rates=_parse_rates(args.rates),
            wait_s=args.wait,
            strict=args.strict,
        )
