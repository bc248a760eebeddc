"""Levy-flight goal selection (Mantegna's algorithm), as the paper's exploration strategy.

Two goal selections (:data:`EXPLORATIONS`): the released code's per-coordinate flight
(:func:`levy_goal_released`, the default for training) and an isotropic flight (:func:`levy_goal`).
A Levy flight mostly takes short steps with occasional long jumps, which keeps exploration
local while still visiting distant parts of the map (Yang 2010, cited by the paper).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from spikenav.core.errors import SpikenavError
from spikenav.core.graph import WaypointGraph

LEVY_BETA = 1.5
LEVY_SCALE_WAYPOINTS = 3.0


def mantegna_sigma(beta: float = LEVY_BETA) -> float:
    """Scale of the numerator normal in Mantegna's algorithm."""
    num = math.gamma(1 + beta) * math.sin(math.pi * beta / 2)
    den = math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2)
    return float((num / den) ** (1 / beta))


def levy_step(rng: np.random.Generator, beta: float = LEVY_BETA) -> float:
    """One Levy-distributed step length ``|u| / |v|^(1/beta)``, u ~ N(0, sigma^2), v ~ N(0, 1)."""
    u = rng.normal(0.0, mantegna_sigma(beta))
    v = rng.normal(0.0, 1.0)
    return float(abs(u) / max(abs(v), 1e-12) ** (1 / beta))


def levy_goal(
    graph: WaypointGraph,
    current: int,
    rng: np.random.Generator,
    beta: float = LEVY_BETA,
    scale: float = LEVY_SCALE_WAYPOINTS,
    min_grid_distance: int = 2,
    allowed: npt.NDArray[np.bool_] | None = None,
    max_tries: int = 10_000,
) -> int:
    """Draw a goal waypoint by a Levy flight from ``current``.

    The jump is ``scale * levy_step`` waypoints in a uniformly random direction, rounded to
    the nearest grid cell; it is redrawn until it lands on a waypoint more than one step away
    (Chebyshev distance >= ``min_grid_distance``) and, if given, with ``allowed[node]`` true.

    Raises
    ------
    SpikenavError
        If no acceptable waypoint is found in ``max_tries`` draws.
    """
    r0, c0 = graph.rowcol[current]
    node_at = graph.node_at
    rows, cols = node_at.shape
    for _ in range(max_tries):
        length = scale * levy_step(rng, beta)
        theta = rng.uniform(0.0, 2 * math.pi)
        r = int(round(r0 + length * math.sin(theta)))
        c = int(round(c0 + length * math.cos(theta)))
        if not (0 <= r < rows and 0 <= c < cols):
            continue
        g = int(node_at[r, c])
        if g < 0 or max(abs(r - r0), abs(c - c0)) < min_grid_distance:
            continue
        if allowed is not None and not allowed[g]:
            continue
        return g
    raise SpikenavError(f"no reachable waypoint found by Levy flight from {graph.cell(current)}")


#: Goal selections: the released code's per-coordinate flight, or the isotropic flight above.
EXPLORATIONS = ("released", "isotropic")


def levy_steps_released(
    rng: np.random.Generator, n: int = 2, beta: float = LEVY_BETA, scale: float = LEVY_SCALE_WAYPOINTS
) -> npt.NDArray[np.float64]:
    """``n`` independent Mantegna steps as the released ``levy_flight(2, 3)`` drew them.

    Each coordinate is ``scale * u / |v| ** (1 / beta)`` with ``v ~ N(0, 1)`` and ``u`` drawn
    with numpy's *standard deviation* ``sigma ** 2`` (the release passes Mantegna's variance
    where numpy wants a standard deviation; kept, it widens the steps). ``scale`` is the
    release's second argument, 3 (read as the step scale in waypoints; docs/modelling.md).
    """
    sigma = mantegna_sigma(beta)
    u = rng.normal(0.0, sigma**2, n)
    v = rng.normal(0.0, 1.0, n)
    steps: npt.NDArray[np.float64] = scale * u / np.maximum(np.abs(v), 1e-12) ** (1 / beta)
    return steps


# Written out, not shared: the same parameters as levy_goal (the two are alternatives behind
# explore_goal), less min_grid_distance, so each signature documents itself.
def levy_goal_released(
    graph: WaypointGraph,
    current: int,
    rng: np.random.Generator,
    beta: float = LEVY_BETA,
    scale: float = LEVY_SCALE_WAYPOINTS,
    allowed: npt.NDArray[np.bool_] | None = None,
    max_tries: int = 10_000,
) -> int:
    """The released exploration: per-coordinate Levy steps, rounded and added to the current
    waypoint, redrawn until they land on an existing waypoint (and, if given, ``allowed``),
    accepted when its Euclidean grid distance from ``current`` is > 1 (so a diagonal
    neighbour, 1.41, is accepted).

    Raises
    ------
    SpikenavError
        If no acceptable waypoint is found in ``max_tries`` draws.
    """
    r0, c0 = (int(x) for x in graph.rowcol[current])
    node_at = graph.node_at
    rows, cols = node_at.shape
    for _ in range(max_tries):
        dr, dc = levy_steps_released(rng, 2, beta, scale)
        r, c = r0 + int(round(dr)), c0 + int(round(dc))
        if not (0 <= r < rows and 0 <= c < cols) or node_at[r, c] < 0:
            continue  # not a waypoint: redraw
        g = int(node_at[r, c])
        if math.hypot(r - r0, c - c0) <= 1 or (allowed is not None and not allowed[g]):
            continue
        return g
    raise SpikenavError(f"no reachable waypoint found by Levy flight from {graph.cell(current)}")


# The parameters both explorations take repeat here, so the dispatcher's signature documents itself.
def explore_goal(
    kind: str,
    graph: WaypointGraph,
    current: int,
    rng: np.random.Generator,
    beta: float = LEVY_BETA,
    scale: float = LEVY_SCALE_WAYPOINTS,
    allowed: npt.NDArray[np.bool_] | None = None,
) -> int:
    """The next goal by exploration ``kind`` (:data:`EXPLORATIONS`).

    Parameters
    ----------
    kind : str
        ``"released"`` (:func:`levy_goal_released`) or ``"isotropic"`` (:func:`levy_goal`).
    graph : WaypointGraph
        The map.
    current : int
        Where the robot is.
    rng : numpy.random.Generator
        The agent's stream.
    beta, scale : float
        The flight's exponent and its step scale in waypoints.
    allowed : bool array, optional
        The waypoints a goal may be (e.g. those reachable from ``current``).

    Returns
    -------
    int
        The goal waypoint.

    Raises
    ------
    SpikenavError
        An unknown ``kind``, or no acceptable waypoint found.

    Examples
    --------
    >>> from spikenav.learning import explore_goal
    >>> import numpy as np
    >>> from spikenav.core.graph import WaypointGraph
    >>> g = WaypointGraph.grid(6, 6)
    >>> goal = explore_goal("released", g, 0, np.random.default_rng(0))
    >>> 0 <= goal < g.n_nodes and goal != 0
    True
    """
    if kind == "released":
        return levy_goal_released(graph, current, rng, beta, scale, allowed=allowed)
    if kind == "isotropic":
        return levy_goal(graph, current, rng, beta, scale, allowed=allowed)
    raise SpikenavError(f"unknown exploration {kind!r}; choose one of {', '.join(EXPLORATIONS)}")
