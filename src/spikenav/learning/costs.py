"""Readings of a driven leg -> its costs in [1, 10] per layer (NaN: no reading, not learned).

A reading is any object with ``current_mean_A``, ``obstacle_fraction`` and ``slope_mean_rad``
(a simulated visit, a bag's leg reading). Each goes through its calibration
(:class:`~spikenav.core.layers.Calibration`, clipped linear map onto [1, 10]); a non-finite reading
is no reading. For the paper's robot the calibration is the release's fixed bands
(:func:`spikenav.worlds.park.calibration.release_calibration`: current 0.6..10 A, slope 0..0.5 rad, obstacle fraction 0..1).

The blocked layer: with the training-time rule (``blocked="timeout"``) a completed leg has no
blocked reading (the release's -1) and only a timed-out leg gets 10; with the waypoint rules as
this project had them (``blocked="arrival"``) every arrival measures blocked = 1, so a blockage
that goes away is unlearned by the same rule.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

import numpy as np
import numpy.typing as npt

from spikenav.core.layers import COST_MAX, Calibration

#: The layers a leg's readings measure (the blocked layer is learned from how a leg ends).
MEASURED = ("current", "obstacle", "slope")
#: Layer name -> one cost per leg.
Costs = dict[str, npt.NDArray[np.float64]]


class Reading(Protocol):
    """A leg's raw readings (a :class:`~spikenav.robot.legs.LegReading`, a bag's leg reading)."""

    @property
    def current_mean_A(self) -> float:
        """Mean drive current over the leg, in amperes."""
        ...

    @property
    def obstacle_fraction(self) -> float:
        """Share of the leg's scans that saw an obstacle, 0..1."""
        ...

    @property
    def slope_mean_rad(self) -> float:
        """Mean slope over the leg, in radians."""
        ...


_RAW = {"current": "current_mean_A", "obstacle": "obstacle_fraction", "slope": "slope_mean_rad"}
#: How a rule learns the blocked layer: on timeouts only, or 1 on every arrival as well.
BLOCKED = ("timeout", "arrival")


def leg_costs(readings: Iterable[Reading], calibration: dict[str, Calibration], blocked: str = "timeout") -> Costs:
    """Costs per leg of ``readings`` (one per reached waypoint, in order).

    Parameters
    ----------
    readings : iterable of readings
        Each with ``current_mean_A``, ``obstacle_fraction`` and ``slope_mean_rad``.
    calibration : dict of str to Calibration
        ``{"current", "obstacle", "slope"}`` -> Calibration.
    blocked : {"timeout", "arrival"}
        How the rule learns the blocked layer (:data:`BLOCKED`).

    Returns
    -------
    dict of str to ndarray
        ``{"current", "obstacle", "slope", "blocked"}`` -> array of ``len(readings)``;
        ``blocked`` is NaN (``"timeout"``) or 1 (``"arrival"``).

    Raises
    ------
    ValueError
        ``blocked`` is neither.

    Examples
    --------
    >>> from spikenav.learning import leg_costs
    >>> from spikenav.robot import LegReading
    >>> from spikenav.worlds.park.calibration import release_calibration
    >>> leg = LegReading(1, 0, 3.0, 30, 10.0, 30.0, 15, 0.5, 0.0, 0.0, 30, True)
    >>> {k: float(v[0]) for k, v in leg_costs([leg], release_calibration(), "arrival").items()}
    {'current': 10.0, 'obstacle': 5.5, 'slope': 1.0, 'blocked': 1.0}
    """
    if blocked not in BLOCKED:
        raise ValueError(f"blocked must be one of {', '.join(BLOCKED)}, not {blocked!r}")
    readings = list(readings)
    out: Costs = {
        k: np.asarray(
            calibration[k].to_cost(np.array([getattr(r, _RAW[k]) for r in readings], np.float64)), dtype=np.float64
        ).reshape(-1)
        for k in MEASURED
    }
    out["blocked"] = np.full(len(readings), np.nan if blocked == "timeout" else 1.0)
    return out


def timeout_costs(reading: Reading | None, calibration: dict[str, Calibration]) -> dict[str, float]:
    """The timed-out leg's costs: blocked 10 and whatever the partial leg read (NaN: nothing)."""
    out = {"blocked": COST_MAX}
    if reading is not None:
        for k, v in leg_costs([reading], calibration).items():
            if k != "blocked":
                out[k] = float(v[0])
    return out
