"""The per-leg table of bag learning: one row per leg, as CSV or JSON.

Columns (:data:`TABLE_FIELDS`)::

    bag, trial, from_row, from_col, to_row, to_col, t0_s, seconds, ticks, status (reached /
    timeout / abandoned), timeout (0/1), current_A, obstacle_fraction, slope_rad,
    cost_current, cost_obstacle, cost_slope, learned (0/1)

A reading or cost that is not finite is written empty (CSV) or null (JSON).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TypedDict

from spikenav.core.graph import WaypointGraph
from spikenav.learning.costs import Costs
from spikenav.robot.replay import MeasuredLeg
from spikenav.robot.status import LegStatus

TABLE_FIELDS = (
    "bag",
    "trial",
    "from_row",
    "from_col",
    "to_row",
    "to_col",
    "t0_s",
    "seconds",
    "ticks",
    "status",
    "timeout",
    "current_A",
    "obstacle_fraction",
    "slope_rad",
    "cost_current",
    "cost_obstacle",
    "cost_slope",
    "learned",
)


class LegRow(TypedDict):
    """One row of the per-leg table (:data:`TABLE_FIELDS`; None: no reading).

    Examples
    --------
    >>> from spikenav.learning.legtable import TABLE_FIELDS, LegRow
    >>> sorted(LegRow.__annotations__) == sorted(TABLE_FIELDS)
    True
    """

    bag: str
    trial: int
    from_row: int
    from_col: int
    to_row: int
    to_col: int
    t0_s: float
    seconds: float
    ticks: int
    status: str
    timeout: int
    current_A: float | None
    obstacle_fraction: float | None
    slope_rad: float | None
    cost_current: float | None
    cost_obstacle: float | None
    cost_slope: float | None
    learned: int


def table_rows(rows: Sequence[LegRow], path: Path) -> str:
    """The per-leg table as CSV or JSON text (by ``path``'s suffix).

    Parameters
    ----------
    rows : sequence of LegRow
        One per leg (:data:`TABLE_FIELDS`).
    path : Path
        Where it goes: ``.json`` gives JSON, anything else CSV.

    Returns
    -------
    str
        The whole table's text, header first.

    Examples
    --------
    >>> from spikenav.learning.legtable import table_rows
    >>> from pathlib import Path
    >>> table_rows([], Path("legs.csv")).split(",")[:3]
    ['bag', 'trial', 'from_row']
    """
    if path.suffix.lower() == ".json":
        return (
            json.dumps(
                {"format": "spikenav-legs", "version": 1, "fields": list(TABLE_FIELDS), "legs": rows},
                indent=1,
                allow_nan=False,
                default=lambda v: None,
            )
            + "\n"
        )
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=TABLE_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return buf.getvalue()


def _finite(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def leg_row(bag: str, trial: int, leg: MeasuredLeg, graph: WaypointGraph, costs: Costs, index: int | None) -> LegRow:
    """The table row of one leg.

    Parameters
    ----------
    bag : str
        The bag the leg was driven in.
    trial : int
        The trial the leg belongs to.
    leg : MeasuredLeg
        The leg's readings and how it ended.
    graph : WaypointGraph
        The model's map (for the waypoints' grid cells).
    costs : dict of str to ndarray
        The costs the trial learned, per reached leg (empty: the trial taught nothing).
    index : int or None
        The leg's place among the trial's reached legs (None: not one of them).

    Returns
    -------
    LegRow
        The leg's row: where it ran, how it ended, its readings and what it taught.

    Examples
    --------
    >>> from spikenav.learning.legtable import leg_row
    >>> from spikenav.core.graph import WaypointGraph
    >>> from spikenav.robot import LegReading
    >>> from spikenav.robot.replay import MeasuredLeg
    >>> from spikenav.robot.status import LegStatus
    >>> reading = LegReading(1, 0, 3.0, 30, 2.0, 6.0, 0, 0.0, 0.1, 3.0, 30, True)
    >>> row = leg_row("a.bag", 0, MeasuredLeg(0, LegStatus.REACHED, 0, 3, reading, {}), WaypointGraph.grid(2, 2), {}, None)
    >>> row["status"], row["to_col"], row["learned"]
    ('reached', 1, 0)
    """
    r = leg.reading
    fr, fc = graph.cell(r.from_node)
    tr, tc = graph.cell(r.node)
    return {
        "bag": bag,
        "trial": int(trial),
        "from_row": fr,
        "from_col": fc,
        "to_row": tr,
        "to_col": tc,
        "t0_s": leg.t0_ns / 1e9,
        "seconds": r.seconds,
        "ticks": r.ticks,
        "status": leg.status.label,
        "timeout": int(leg.status == LegStatus.TIMED_OUT),
        "current_A": _finite(r.current_mean_A),
        "obstacle_fraction": _finite(r.obstacle_fraction),
        "slope_rad": _finite(r.slope_mean_rad),
        "cost_current": _finite(costs["current"][index]) if index is not None else None,
        "cost_obstacle": _finite(costs["obstacle"][index]) if index is not None else None,
        "cost_slope": _finite(costs["slope"][index]) if index is not None else None,
        "learned": int(bool(costs) and leg.status != LegStatus.ABANDONED),
    }
