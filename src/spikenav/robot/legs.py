"""One waypoint leg: its accumulators while driving, and the readings it ends with.

Accumulator vector ``L`` (zeroed by :func:`start_leg` at the start of each leg):

* ``L_TICKS``: control ticks; ``L_OBS``: ticks with an obstacle in view;
* ``L_CUR``, ``L_NCUR``: sum and count of current readings (``min(left, right)``);
* ``L_SLOPE``, ``L_NSLOPE``: sum and count of ``|pitch| + |roll|`` readings;
* ``L_REACHED``: 1 once the waypoint is reached.

The leg's readings are the means (current: per driver message; slope: per IMU message; obstacle:
share of control ticks with an obstacle in view), see :class:`LegReading`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from numba import njit

from spikenav.robot.arrays import FloatArray
from spikenav.robot.status import LegStatus

L_TICKS, L_OBS, L_CUR, L_NCUR, L_SLOPE, L_NSLOPE, L_REACHED = range(7)
N_LEG = 7


@njit(cache=True)
def clear_leg(L: FloatArray) -> None:
    """Zero the accumulators."""
    for k in range(L.shape[0]):
        L[k] = 0.0


@dataclass
class LegReading:
    """Raw measures of one waypoint leg (before calibration): what the robot learns from.

    Attributes
    ----------
    node, from_node : int
        Waypoint entered and the waypoint the leg started from.
    seconds : float
        Time of the leg (``ticks * dt`` in the simulator, stamps in a recording).
    ticks : int
        Control ticks.
    current_mean_A : float
        Mean of ``min(left, right)`` driver current over the driver messages (NaN: none).
    charge_As : float
        Charge drawn over the leg: the mean current times the leg's ticks times the control
        period (the current sum times the period when there is one reading per tick).
    obstacle_ticks : int
        Ticks with an obstacle (a run of LiDAR hits) in view.
    obstacle_fraction : float
        ``obstacle_ticks / ticks``.
    slope_mean_rad, slope_sum_rad : float
        Mean and sum of ``|pitch| + |roll|`` IMU readings.
    slope_readings : int
        Number of IMU readings summed.
    reached : bool
        False when the leg timed out (the measures cover the time spent).
    faults : dict
        Sensor faults injected on this leg (simulator) and readings the robot held or rejected.

    Examples
    --------
    >>> from spikenav.robot import LegReading
    >>> import numpy as np
    >>> accumulators = np.array([30, 6, 60.0, 30, 3.0, 30, 1])  # L_TICKS ... L_REACHED
    >>> leg = LegReading.from_accumulators(node=4, from_node=3, L=accumulators, dt=0.1)
    >>> leg.seconds, leg.current_mean_A, leg.obstacle_fraction, leg.reached
    (3.0, 2.0, 0.2, True)
    """

    node: int
    from_node: int
    seconds: float
    ticks: int
    current_mean_A: float
    charge_As: float
    obstacle_ticks: int
    obstacle_fraction: float
    slope_mean_rad: float
    slope_sum_rad: float
    slope_readings: int
    reached: bool
    faults: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return asdict(self)

    @classmethod
    def from_accumulators(
        cls, node: int, from_node: int, L: FloatArray, dt: float, seconds: float | None = None
    ) -> LegReading:
        """The readings of a finished leg from its accumulators (``seconds`` defaults to ``ticks * dt``)."""
        ticks = int(L[L_TICKS])
        nan = float("nan")
        ncur, nslope = int(L[L_NCUR]), int(L[L_NSLOPE])
        # each current reading stands for its share of the leg's time: one per tick in the
        # simulators, five per tick from a 50 Hz DriveFeedback
        charge = L[L_CUR] * dt if ncur == ticks else (L[L_CUR] / ncur * ticks * dt if ncur else 0.0)
        return cls(
            node=int(node),
            from_node=int(from_node),
            seconds=ticks * dt if seconds is None else float(seconds),
            ticks=ticks,
            current_mean_A=float(L[L_CUR] / ncur) if ncur else nan,
            charge_As=float(charge),
            obstacle_ticks=int(L[L_OBS]),
            obstacle_fraction=float(L[L_OBS] / ticks) if ticks else nan,
            slope_mean_rad=float(L[L_SLOPE] / nslope) if nslope else nan,
            slope_sum_rad=float(L[L_SLOPE]),
            slope_readings=nslope,
            reached=bool(L[L_REACHED] > 0.5),
        )


def summarize_legs(legs: Sequence[LegReading]) -> dict[str, float]:
    """Table I style totals of a path: charge, mean current, obstacle percentage, slope.

    Parameters
    ----------
    legs : sequence of LegReading

    Returns
    -------
    dict
        ``charge_As`` (total), ``mean_current_A`` (charge / time), ``obstacle_pct`` (obstacle
        ticks / ticks * 100), ``slope_deg`` (mean |pitch|+|roll| over all readings, degrees),
        ``seconds`` and ``ticks``.

    Examples
    --------
    >>> from spikenav.robot import LegReading, summarize_legs
    >>> legs = [LegReading(1, 0, 3.0, 30, 2.0, 6.0, 3, 0.1, 0.1, 3.0, 30, True),
    ...         LegReading(2, 1, 1.0, 10, 4.0, 4.0, 0, 0.0, 0.0, 0.0, 10, True)]
    >>> totals = summarize_legs(legs)
    >>> totals["charge_As"], totals["mean_current_A"], totals["obstacle_pct"]
    (10.0, 2.5, 7.5)
    """
    ticks = sum(v.ticks for v in legs)
    secs = sum(v.seconds for v in legs)
    charge = sum(v.charge_As for v in legs)
    n_slope = sum(v.slope_readings for v in legs)
    return {
        "charge_As": float(charge),
        "mean_current_A": float(charge / secs) if secs > 0 else float("nan"),
        "obstacle_pct": 100.0 * sum(v.obstacle_ticks for v in legs) / ticks if ticks else float("nan"),
        "slope_deg": math.degrees(sum(v.slope_sum_rad for v in legs) / n_slope) if n_slope else float("nan"),
        "seconds": float(secs),
        "ticks": int(ticks),
    }


@dataclass
class DriveResult:
    """Outcome of driving a path (``World.drive`` and every other world's drive).

    Attributes
    ----------
    visits : list of LegReading
        One per waypoint entered (attempted), in order, not including the start.
    timed_out : bool
        True when a waypoint was not reached in time; the drive stopped there.
    timeout_node : int or None
        The waypoint that was not reached.
    end_node : int
        Where the robot is now (the previous waypoint after a timeout).
    seconds : float
        Seconds spent, including the drive back after a timeout.
    start_node : int
        Where the drive began.
    untaught : list of (LegReading, str)
        Legs that ended with no evidence about their waypoint (a sensor outage, a plan replaced
        before the timeout), with their :class:`~.status.LegStatus` label; not learned from.

    Examples
    --------
    >>> from spikenav.robot import DriveResult, LegReading
    >>> from spikenav.robot.status import LegStatus
    >>> drive = DriveResult(start_node=0)
    >>> drive.add_leg(LegReading(1, 0, 3.0, 30, 2.0, 6.0, 0, 0.0, 0.1, 3.0, 30, True), LegStatus.REACHED)
    >>> drive.add_leg(LegReading(2, 1, 45.0, 450, 2.0, 90.0, 0, 0.0, 0.1, 45.0, 450, False), LegStatus.TIMED_OUT)
    >>> drive.timed_out, drive.timeout_node, len(drive.visits)
    (True, 2, 2)
    """

    visits: list[LegReading] = field(default_factory=list)
    timed_out: bool = False
    timeout_node: int | None = None
    end_node: int = -1
    seconds: float = 0.0
    start_node: int = -1
    untaught: list[tuple[LegReading, str]] = field(default_factory=list)

    def add_leg(self, reading: LegReading, status: int) -> None:
        """Book a finished leg by how it ended: reached and timed-out legs are visits (a timeout
        blocks its waypoint), the others are kept apart in ``untaught``.
        """
        status = LegStatus(status)
        if not status.teaches:
            self.untaught.append((reading, status.label))
            return
        self.visits.append(reading)
        if status is LegStatus.TIMED_OUT:
            self.timed_out, self.timeout_node = True, int(reading.node)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (visits as dicts)."""
        return asdict(self)

    def fault_counts(self) -> dict[str, int]:
        """Fault and handling counters summed over the legs (``{}`` for a drive of no legs)."""
        total: dict[str, int] = {}
        for v in self.visits:
            for k, n in v.faults.items():
                total[k] = int(total.get(k, 0)) + int(n)
        for _reading, label in self.untaught:
            key = "legs_" + label.replace("-", "_")
            total[key] = total.get(key, 0) + 1
        return total
