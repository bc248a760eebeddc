"""The one learning step of a driven trial: readings -> per-leg costs -> delay update.

Used by the simulated agent (:mod:`spikenav.learning.agent`), bag learning (:mod:`spikenav.learning.bags`),
the adaptation experiment and the ROS nodes, so they all learn alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spikenav.core.layers import Calibration
from spikenav.learning import eprop
from spikenav.learning.costs import MEASURED, leg_costs, timeout_costs
from spikenav.learning.rules import apply_rule, check_rule

#: Which leg's costs a waypoint entered learns from: its own, or the one before's.
LEGS = ("own", "previous")


@dataclass
class LearnedTrial:
    """What one step learned from: the chain driven, the costs per leg and the traces."""

    chain: list[int]
    costs: dict[str, np.ndarray]
    elig: np.ndarray
    timeout_node: int | None


def pair_legs(costs: dict[str, np.ndarray], legs: str = "own") -> dict[str, np.ndarray]:
    """The costs each entered waypoint learns from: its own leg's, or with ``"previous"`` the
    leg before's for the measured layers (the first keeps its own).
    """
    if legs not in LEGS:
        raise eprop.EpropError(f"legs must be one of {', '.join(LEGS)}, not {legs!r}")
    if legs == "own":
        return costs
    return {k: (np.concatenate([v[:1], v[:-1]]) if k in MEASURED else v) for k, v in costs.items()}


def learn_trial(model, plan, start: int, reached, calibration: dict[str, Calibration], rule: str = "driven",
                delta: float = eprop.DELTA, tau: float = eprop.TAU, timeout=None, timeout_node: int | None = None,
                legs: str = "own") -> LearnedTrial:
    """Learn one trial into ``model.layers`` in place.

    Parameters
    ----------
    model : the model planned on (its layers are updated).
    plan : the trial's SWP plan (``first_spike`` and ``steps`` give the traces, Eq. 6).
    start : the waypoint the trial started from (it learns nothing itself).
    reached : readings of the legs that reached their waypoint, in order, each with ``node``.
    calibration : ``{"current", "obstacle", "slope"}`` -> Calibration.
    rule : one of :data:`spikenav.learning.rules.RULES`.
    timeout : the reading of the leg that timed out (``node`` the waypoint not reached), or
        give ``timeout_node`` alone.
    legs : ``"own"`` or ``"previous"`` (:func:`pair_legs`).
    """
    check_rule(rule)
    elig = eprop.eligibility(plan.first_spike, plan.steps, tau)
    chain = [int(start)] + [int(r.node) for r in reached]
    costs = pair_legs(leg_costs(reached, calibration, "timeout" if rule == "driven" else "arrival"), legs)
    if timeout is not None and timeout_node is None:
        timeout_node = int(timeout.node)
    apply_rule(rule, model.layers, model.graph, chain, costs, elig, delta=delta, timeout_node=timeout_node,
               timeout_costs=timeout_costs(timeout, calibration) if timeout is not None else None)
    return LearnedTrial(chain, costs, elig, timeout_node)
