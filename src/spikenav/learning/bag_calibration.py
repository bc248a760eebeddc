"""The calibration bag learning uses: given, recorded in a bag, in the model's metadata, or fitted to the bags' legs."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from spikenav.core.layers import Calibration
from spikenav.formats.bags.read import BagData
from spikenav.formats.bags.topics import BagError
from spikenav.learning.costs import MEASURED
from spikenav.robot.replay import MeasuredLeg
from spikenav.robot.status import LegStatus
from spikenav.worlds.park.calibration import fit_calibration


def load_calibration(path: str | Path) -> dict[str, Calibration]:
    """The calibrations of current, obstacle and slope in a run's ``config.json`` or a calibration JSON.

    Parameters
    ----------
    path : str or Path
        The JSON file (``--calibration``).

    Raises
    ------
    BagError
        The file cannot be read or holds no calibration of the three layers.
    """
    try:
        raw = json.loads(Path(path).read_text())
        raw = raw.get("calibration", raw)
        return {k: Calibration(**raw[k]) for k in MEASURED}
    except OSError as exc:
        raise BagError(f"cannot read calibration {path}: {exc.strerror or exc}") from None
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise BagError(f"{path} holds no calibration of current, obstacle and slope ({exc})") from None


def choose_calibration(
    given: dict[str, Calibration] | None,
    bags: Sequence[BagData],
    legs: Iterable[MeasuredLeg],
    meta: Mapping[str, Any],
    notes: list[str],
) -> tuple[dict[str, Calibration], str]:
    """The calibration and where it came from: given, a bag's message, the model's metadata, or fitted.

    Parameters
    ----------
    given : dict or None
        The ``--calibration`` file's (:func:`load_calibration`).
    bags : sequence of BagData
        The bags read, in order: the first with a calibration message gives it.
    legs : iterable of MeasuredLeg
        Every bag's legs: the reached ones are fitted (mean +/- 2 sd) when nothing else gives one.
    meta : mapping
        The starting model's metadata (its ``calibration``).
    notes : list of str
        A line is added when the calibration is fitted.

    Returns
    -------
    calibration : dict of str to Calibration
    source : str
        Where it came from, in words.

    Raises
    ------
    BagError
        Nothing gives a calibration and fewer than two measured legs fit one.
    """
    if given is not None:
        return given, "--calibration"
    for data in bags:
        if data.calibration is not None:
            return data.calibration, f"{data.path} (calibration message)"
    if isinstance(meta.get("calibration"), dict):
        try:
            return {k: Calibration(**meta["calibration"][k]) for k in MEASURED}, "model metadata"
        except (KeyError, TypeError):
            pass
    r = [leg.reading for leg in legs if leg.status == LegStatus.REACHED and leg.reading.ticks]
    cur = [x.current_mean_A for x in r if math.isfinite(x.current_mean_A)]
    slo = [x.slope_mean_rad for x in r if math.isfinite(x.slope_mean_rad)]
    obs = [x.obstacle_fraction for x in r if math.isfinite(x.obstacle_fraction)]
    if min(len(cur), len(slo), len(obs)) < 2:
        raise BagError("no calibration given and fewer than two measured legs to fit one (--calibration)")
    notes.append("calibration fitted to the bags' own legs (mean +/- 2 sd)")
    return fit_calibration(cur, obs, slo), "fitted to the bags' legs"
