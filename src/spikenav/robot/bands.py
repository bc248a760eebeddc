"""The released robot code's fixed cost bands, for a robot that is not calibrated by driving.

``rob_jackal.py`` (the authors' release) maps a leg's mean reading linearly onto [1, 10]
between fixed bands and clips: current ``CURRMIN``/``CURRMAX`` in A, slope (mean |roll| +
|pitch|) in rad, obstacle as the blocked share of the leg. The live node uses them by default
for the paper's robot (the authors' Jackal topic map), instead of 40 calibration drives.
"""

from __future__ import annotations

from ..layers import Calibration

#: (low, high) per measured layer: low maps to cost 1, high to cost 10.
RELEASE_BANDS = {"current": (0.6, 10.0), "obstacle": (0.0, 1.0), "slope": (0.0, 0.5)}


def release_calibration() -> dict[str, Calibration]:
    """:data:`RELEASE_BANDS` as calibrations (``mean +/- 2 sd`` spanning each band)."""
    return {k: Calibration(mean=(lo + hi) / 2.0, sd=(hi - lo) / 4.0, n_sd=2.0) for k, (lo, hi) in RELEASE_BANDS.items()}
