"""Sensor faults of the simulated robot: a seeded, documented fault model.

Each fault kind has a rate (a probability per reading) and, where it has one, a magnitude:

================  ==========================  =====================================================
kind              rate is per                 what the sensor produces
================  ==========================  =====================================================
``gps_dropout``   GPS fix (every 0.2 s)       a NaN fix (no satellites)
``gps_jump``      GPS fix                     the fix jumps ``gps_jump_m`` in a random direction
``imu_spike``     IMU reading (every tick)    pitch, roll or heading jumps by +/- ``imu_spike_rad``
``lidar_missing`` LiDAR scan (every tick)     no scan arrives
``lidar_zero``    LiDAR scan                  a scan whose every range is 0 (the driver's "no return")
``current_spike`` motor-current reading       the reading jumps by +/- ``current_spike_A``
================  ==========================  =====================================================

The draws come from the world's own ``np.random.Generator``, so a run with faults is
reproducible by its seed; a kind with rate 0 draws nothing, so a run without faults is
bit-identical to one from before faults existed.

How the robot copes (in :mod:`spikenav.robot.sensing` and :mod:`spikenav.robot.obstacles`,
the same code for every world and every recording; counted per leg):

* ``gps_held``: a non-finite fix is dropped; the estimate runs on odometry, the last good
  fix is kept;
* ``gps_rejected``: a fix farther from the last good fix than the robot could have driven
  (``gps_gate_m + 1.5 * speed * seconds since that fix``) is rejected;
* ``imu_held``: a tilt reading beyond ``imu_tilt_limit_rad`` or a heading reading more than
  ``imu_heading_gate_rad`` from the gyro prediction is replaced by the last good / predicted one;
* ``lidar_held``: a missing or all-zero scan is no reading: the last scan's verdict (obstacle in
  view, blocked, side) is held, neither "clear" nor "blocked" by itself;
* ``current_held``: a current reading outside ``[0, current_limit_A]`` is replaced by the last good one.

These happen before the readings are summed into a waypoint's measures, which the
calibration then clamps to mean +/- 2 sd (the paper's outlier handling) before they become
costs. A leg still ends by reaching the waypoint or by the 45 s timeout.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from spikenav._util.numbers import is_finite_number
from spikenav.robot.state import HANDLED_KINDS
from spikenav.worlds.park.config import WorldConfigError

#: Fault kinds, in the order of their counters.
FAULT_KINDS = ("gps_dropout", "gps_jump", "imu_spike", "lidar_missing", "lidar_zero", "current_spike")
#: What the robot did about them (:data:`spikenav.robot.state.HANDLED_KINDS`), after the kinds.
#: Every counter a leg reports: the faults injected, then the readings handled.
COUNTERS = FAULT_KINDS + HANDLED_KINDS

# ---- fault parameter vector indices (SensorFaults.vector)
F_GPS_DROPOUT, F_GPS_JUMP, F_GPS_JUMP_M, F_IMU_SPIKE, F_IMU_SPIKE_RAD = range(5)
F_LIDAR_MISSING, F_LIDAR_ZERO, F_CURRENT_SPIKE, F_CURRENT_SPIKE_A = range(5, 9)
N_FAULT_PARAMS = 9

# ---- injected-fault counter indices (same order as FAULT_KINDS); the robot counts what it
# handled in its own vector (spikenav.robot.state.H_*)
C_GPS_DROPOUT, C_GPS_JUMP, C_IMU_SPIKE, C_LIDAR_MISSING, C_LIDAR_ZERO, C_CURRENT_SPIKE = range(6)
N_FAULT_COUNTERS = 6
N_COUNTERS = N_FAULT_COUNTERS + len(HANDLED_KINDS)


class FaultConfigError(WorldConfigError):
    """A fault specification is malformed: unknown kind, rate outside [0, 1], bad magnitude."""


@dataclass(frozen=True)
class SensorFaults:
    """Rates (probability per reading) and magnitudes of the simulated sensor faults.

    Attributes
    ----------
    gps_dropout, gps_jump : float
        Probability that a GPS fix is NaN / jumps by ``gps_jump_m`` metres.
    imu_spike : float
        Probability that an IMU reading carries a spike of ``imu_spike_rad`` on one axis.
    lidar_missing, lidar_zero : float
        Probability that a scan is missing / all zero (their sum at most 1).
    current_spike : float
        Probability that a motor-current reading jumps by ``current_spike_A``.

    Raises
    ------
    FaultConfigError
        A rate outside [0, 1], a non-positive or non-finite magnitude.

    Examples
    --------
    >>> from spikenav.worlds import SensorFaults, make_world
    >>> faults = SensorFaults(gps_dropout=0.1, lidar_missing=0.05)
    >>> SensorFaults.from_dict(faults.to_dict()) == faults
    True
    >>> world = make_world("park", seed=0, faults=faults, rows=4, cols=4, root_zones=())
    >>> world.faults.gps_dropout
    0.1
    """

    # Written out, not shared: one field per fault, a declaration that only looks like other settings'.
    gps_dropout: float = 0.0
    gps_jump: float = 0.0
    gps_jump_m: float = 15.0
    imu_spike: float = 0.0
    imu_spike_rad: float = 1.5
    lidar_missing: float = 0.0
    lidar_zero: float = 0.0
    current_spike: float = 0.0
    current_spike_A: float = 40.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not is_finite_number(v):
                raise FaultConfigError(f"fault {f.name} must be a finite number, got {v!r}")
            if f.name in FAULT_KINDS and not 0.0 <= v <= 1.0:
                raise FaultConfigError(f"fault rate {f.name} must be in [0, 1], got {v!r}")
            if f.name not in FAULT_KINDS and not v > 0:
                raise FaultConfigError(f"fault magnitude {f.name} must be positive, got {v!r}")
        if self.lidar_missing + self.lidar_zero > 1.0:
            raise FaultConfigError("lidar_missing + lidar_zero must be at most 1")

    @property
    def enabled(self) -> bool:
        """True when any fault kind has a positive rate."""
        return any(getattr(self, k) > 0 for k in FAULT_KINDS)

    def vector(self) -> np.ndarray:
        """The parameter vector the simulator kernel reads (indices ``F_*``)."""
        v = np.zeros(N_FAULT_PARAMS)
        v[F_GPS_DROPOUT], v[F_GPS_JUMP], v[F_GPS_JUMP_M] = self.gps_dropout, self.gps_jump, self.gps_jump_m
        v[F_IMU_SPIKE], v[F_IMU_SPIKE_RAD] = self.imu_spike, self.imu_spike_rad
        v[F_LIDAR_MISSING], v[F_LIDAR_ZERO] = self.lidar_missing, self.lidar_zero
        v[F_CURRENT_SPIKE], v[F_CURRENT_SPIKE_A] = self.current_spike, self.current_spike_A
        return v

    def to_dict(self) -> dict:
        """The fields that differ from the defaults (``{}`` for no faults); JSON-friendly."""
        default = SensorFaults()
        return {k: v for k, v in asdict(self).items() if v != getattr(default, k)}

    @classmethod
    def from_dict(cls, d: dict | None) -> SensorFaults:
        """Inverse of :meth:`to_dict`; unknown names raise :class:`FaultConfigError`."""
        d = dict(d or {})
        known = {f.name for f in fields(cls)}
        for k in d:
            if k not in known:
                raise FaultConfigError(f"unknown fault {k!r}; known: {', '.join(sorted(known))}")
        return cls(**d)

    @classmethod
    def parse(cls, text: str | None) -> SensorFaults:
        """Parse ``"gps_dropout=0.1,imu_spike=0.05"``, a preset name, or both (``"mild,gps_jump=0.2"``).

        Parameters
        ----------
        text : str or None
            Comma-separated items; each is a preset (see :data:`PRESETS`), ``all=RATE``
            (every kind at that rate; at most 0.5, as the two LiDAR kinds share a scan), or ``NAME=VALUE`` for a rate or a magnitude. Later
            items override earlier ones. None or ``""`` means no faults.

        Returns
        -------
        SensorFaults

        Raises
        ------
        FaultConfigError
            Unknown preset or name, a value that is not a number, or a value out of range.
        """
        values: dict = {}
        for item in (text or "").split(","):
            item = item.strip()
            if not item:
                continue
            if "=" not in item:
                if item not in PRESETS:
                    raise FaultConfigError(f"unknown fault preset {item!r}; presets: {', '.join(PRESETS)}")
                values.update(PRESETS[item])
                continue
            name, _, raw = (s.strip() for s in item.partition("="))
            try:
                value = float(raw)
            except ValueError:
                raise FaultConfigError(f"fault {name!r} needs a number, got {raw!r}") from None
            if name == "all":
                values.update({k: value for k in FAULT_KINDS})
            else:
                values[name] = value
        return cls.from_dict(values)


#: Named fault mixes for ``spikenav train --faults``.
PRESETS = {
    "none": {},
    "mild": {k: 0.02 for k in FAULT_KINDS},
    "harsh": {
        "gps_dropout": 0.3,
        "gps_jump": 0.1,
        "imu_spike": 0.1,
        "lidar_missing": 0.1,
        "lidar_zero": 0.1,
        "current_spike": 0.1,
    },
}


def counts_dict(faults: np.ndarray, handled: np.ndarray) -> dict[str, int]:
    """Injected-fault counters (indices ``C_*``) and the robot's handled-reading counters as
    ``{name: count}`` over :data:`COUNTERS`.
    """
    out = {name: int(faults[i]) for i, name in enumerate(FAULT_KINDS)}
    out.update({name: int(handled[i]) for i, name in enumerate(HANDLED_KINDS)})
    return out


def add_counts(total: dict[str, int], more: dict[str, int]) -> dict[str, int]:
    """Sum two ``{name: count}`` dicts (missing names count 0); returns ``total`` updated."""
    for k, v in more.items():
        total[k] = int(total.get(k, 0)) + int(v)
    return total
