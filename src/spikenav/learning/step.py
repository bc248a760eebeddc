"""The one learning step of a driven trial: readings -> per-leg costs -> delay update.

Used by the simulated agent (:mod:`spikenav.learning.agent`), bag learning (:mod:`spikenav.learning.bags`),
the adaptation experiment and the ROS nodes, so they all learn alike. :func:`learn_trial`
takes the readings; :func:`learn_drive` takes a world's drive and picks the readings out of it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import Calibration, CostLayers
from spikenav.learning import eprop
from spikenav.learning.costs import MEASURED, Costs, Reading, leg_costs, timeout_costs
from spikenav.learning.rules import apply_rule, check_rule
from spikenav.planners.base import PlanResult
from spikenav.robot.legs import DriveResult

#: Which leg's costs a waypoint entered learns from: its own, or the one before's.
LEGS = ("own", "previous")


class LearningModel(Protocol):
    """What the step reads and moves: a map and its cost layers (a :class:`spikenav.Model`)."""

    @property
    def graph(self) -> WaypointGraph:
        """The waypoint graph whose edges the layers cost."""
        ...

    @property
    def layers(self) -> CostLayers:
        """The cost layers the step moves."""
        ...


class NodeReading(Reading, Protocol):
    """A leg's readings and the waypoint it drove to."""

    @property
    def node(self) -> int:
        """The waypoint the leg drove to."""
        ...


@dataclass
class LearnedTrial:
    """What one step learned from: the chain driven, the costs per leg and the traces.

    Attributes
    ----------
    chain : list of int
        The start, then every waypoint reached, in order.
    costs : dict of str to ndarray
        Layer -> cost per reached leg (after :func:`pair_legs`; NaN: no reading).
    elig : ndarray
        The eligibility trace of every neuron (Eq. 6).
    timeout_node : int or None
        The waypoint not reached, if a leg timed out.

    Examples
    --------
    >>> from spikenav.learning import LearnedTrial
    >>> import numpy as np
    >>> t = LearnedTrial([0, 1], {"current": np.array([2.0])}, np.ones(2), None)
    >>> t.chain[1:]
    [1]
    """

    chain: list[int]
    costs: Costs
    elig: npt.NDArray[np.float64]
    timeout_node: int | None


def pair_legs(costs: Costs, legs: str = "own") -> Costs:
    """The costs each entered waypoint learns from.

    Parameters
    ----------
    costs : dict of str to ndarray
        Layer -> cost per reached leg, in driving order.
    legs : {"own", "previous"}
        ``"own"``: each waypoint its own leg's costs (``costs`` itself); ``"previous"``: the leg
        before's for the measured layers (the first keeps its own).

    Returns
    -------
    dict of str to ndarray
        Layer -> cost per entered waypoint, in driving order.

    Raises
    ------
    EpropError
        ``legs`` is neither.

    Examples
    --------
    >>> from spikenav.learning import pair_legs
    >>> import numpy as np
    >>> pair_legs({"current": np.array([2.0, 5.0, 7.0])}, "previous")["current"]
    array([2., 2., 5.])
    """
    if legs not in LEGS:
        raise eprop.EpropError(f"legs must be one of {', '.join(LEGS)}, not {legs!r}")
    if legs == "own":
        return costs
    return {k: (np.concatenate([v[:1], v[:-1]]) if k in MEASURED else v) for k, v in costs.items()}


def learn_trial(
    model: LearningModel,
    plan: PlanResult,
    start: int,
    reached: Iterable[NodeReading],
    calibration: dict[str, Calibration],
    rule: str = "driven",
    delta: float = eprop.DELTA,
    tau: float = eprop.TAU,
    timeout: NodeReading | None = None,
    timeout_node: int | None = None,
    legs: str = "own",
) -> LearnedTrial:
    """Learn one trial into ``model.layers`` in place.

    Parameters
    ----------
    model : Model
        The model planned on (its layers are updated).
    plan : PlanResult
        The trial's SWP plan (``first_spike`` and ``steps`` give the traces, Eq. 6).
    start : int
        The waypoint the trial started from (it learns nothing itself).
    reached : sequence of readings
        Readings of the legs that reached their waypoint, in order, each with ``node``.
    calibration : dict of str to Calibration
        ``{"current", "obstacle", "slope"}`` -> Calibration.
    rule : str
        One of :data:`spikenav.learning.rules.RULES`.
    delta, tau : float
        E-prop's learning rate and eligibility time constant.
    timeout : reading or None
        The reading of the leg that timed out (``node`` the waypoint not reached), or give
        ``timeout_node`` alone.
    timeout_node : int or None
        The waypoint not reached.
    legs : {"own", "previous"}
        Which leg's costs a waypoint learns from (:func:`pair_legs`).

    Returns
    -------
    LearnedTrial

    Raises
    ------
    EpropError
        An unknown rule or leg pairing, a plan without first-spike times (not an SWP plan).

    Examples
    --------
    >>> from spikenav.learning import learn_trial
    >>> from spikenav import Model, WaypointGraph
    >>> from spikenav.core.layers import STANDARD_LAYERS
    >>> from spikenav.robot import LegReading
    >>> from spikenav.worlds.park.calibration import release_calibration
    >>> model = Model(WaypointGraph.grid(3, 3))
    >>> plan = model.planner("swp", STANDARD_LAYERS).plan(0, 2)
    >>> legs = [LegReading(n, f, 3.0, 30, 9.0, 27.0, 30, 1.0, 0.4, 12.0, 30, True)
    ...         for f, n in zip(plan.nodes[:-1], plan.nodes[1:])]
    >>> step = learn_trial(model, plan, 0, legs, release_calibration())
    >>> step.chain == plan.nodes, bool(model.layers["current"].max() > 1)
    (True, True)
    """
    check_rule(rule)
    if plan.first_spike is None:
        raise eprop.EpropError(f"learning needs an SWP plan's first-spike times; {plan.planner} gives none")
    reached = list(reached)
    elig = eprop.eligibility(plan.first_spike, plan.steps, tau)
    chain = [int(start)] + [int(r.node) for r in reached]
    costs = pair_legs(leg_costs(reached, calibration, "timeout" if rule == "driven" else "arrival"), legs)
    if timeout is not None and timeout_node is None:
        timeout_node = int(timeout.node)
    stuck = timeout_costs(timeout, calibration) if timeout is not None else None  # the timed-out leg's costs
    apply_rule(
        rule, model.layers, model.graph, chain, costs, elig, delta=delta, timeout_node=timeout_node, timeout_costs=stuck
    )
    return LearnedTrial(chain, costs, elig, timeout_node)


def learn_drive(
    model: LearningModel,
    plan: PlanResult,
    start: int,
    drive: DriveResult,
    calibration: dict[str, Calibration],
    rule: str = "driven",
    delta: float = eprop.DELTA,
    tau: float = eprop.TAU,
    legs: str = "own",
) -> LearnedTrial:
    """:func:`learn_trial` of a world's drive: its reached legs and, after a timeout, the timed-out leg.

    Parameters
    ----------
    model, plan, start, calibration, rule, delta, tau, legs
        As :func:`learn_trial`.
    drive : DriveResult
        What ``World.drive(plan.nodes)`` (or a drive of another path from ``start``) returned.

    Returns
    -------
    LearnedTrial

    Examples
    --------
    >>> from spikenav.learning import learn_drive
    >>> from spikenav import Model, WaypointGraph
    >>> from spikenav.core.layers import STANDARD_LAYERS
    >>> from spikenav.robot import DriveResult, LegReading
    >>> from spikenav.worlds.park.calibration import release_calibration
    >>> model = Model(WaypointGraph.grid(3, 3))
    >>> plan = model.planner("swp", STANDARD_LAYERS).plan(0, 2)
    >>> drive = DriveResult(start_node=0)
    >>> drive.add_leg(LegReading(plan.nodes[1], 0, 45.0, 450, 9.0, 405.0, 0, 0.0, 0.1, 45.0, 450, False), -1)
    >>> learn_drive(model, plan, 0, drive, release_calibration()).timeout_node == plan.nodes[1]
    True
    """
    reached = [v for v in drive.visits if v.reached]
    timeout = (
        next((v for v in drive.visits if not v.reached and int(v.node) == drive.timeout_node), None)
        if drive.timed_out
        else None
    )
    return learn_trial(
        model,
        plan,
        start,
        reached,
        calibration,
        rule=rule,
        delta=delta,
        tau=tau,
        timeout=timeout,
        timeout_node=drive.timeout_node if drive.timed_out else None,
        legs=legs,
    )
