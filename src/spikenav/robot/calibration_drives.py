"""Calibration drives: the random routes a robot drives to fit its sensor -> cost bands, and the readings kept.

The park (:mod:`spikenav.worlds.park.calibration`) and a ROS robot
(:mod:`spikenav.ros.ros1.legs`) calibrate the same way: routes of a drawn number of
waypoints, each step to a random neighbour and never straight back unless at a dead end, and
from each waypoint reached with at least one tick its mean current, obstacle fraction and mean
slope. The draws from the generator are in this one order (same seed, same routes).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from spikenav.core.graph import WaypointGraph
from spikenav.robot.legs import LegReading


def calibration_route(graph: WaypointGraph, start: int, steps: tuple[int, int], rng: np.random.Generator) -> list[int]:
    """A random route from ``start`` of ``steps[0]`` to ``steps[1]`` moves (the count drawn first).

    Parameters
    ----------
    graph : WaypointGraph
    start : int
        The waypoint the robot stands on.
    steps : (int, int)
        Fewest and most moves (both included).
    rng : numpy.random.Generator
        Draws the count, then each move's neighbour.

    Returns
    -------
    list of int
        ``start`` and the waypoints driven to; no move goes straight back unless at a dead end.

    Examples
    --------
    >>> import numpy as np
    >>> from spikenav.core.graph import WaypointGraph
    >>> from spikenav.robot.calibration_drives import calibration_route
    >>> route = calibration_route(WaypointGraph.grid(3, 3, 10.0), 4, (3, 5), np.random.default_rng(0))
    >>> route[0], 4 <= len(route) <= 6
    (4, True)
    """
    route = [int(start)]
    for _ in range(int(rng.integers(steps[0], steps[1] + 1))):
        nb = graph.neighbours(route[-1])
        if len(route) > 1:
            nb = nb[nb != route[-2]] if len(nb) > 1 else nb
        route.append(int(nb[rng.integers(len(nb))]))
    return route


def add_band_readings(
    visits: Iterable[LegReading], current: list[float], obstacle: list[float], slope: list[float]
) -> None:
    """Append each visit's mean current, obstacle fraction and mean slope (visits with no tick are skipped).

    Parameters
    ----------
    visits : iterable of LegReading
        The legs of a calibration drive.
    current, obstacle, slope : list of float
        The readings so far, appended to in place.
    """
    for v in visits:
        if v.ticks:
            current.append(v.current_mean_A)
            obstacle.append(v.obstacle_fraction)
            slope.append(v.slope_mean_rad)
