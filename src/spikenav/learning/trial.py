"""One trial of the continual-learning loop: Levy-flight goal -> SWP plan -> drive -> measure -> E-prop.

Data flows one way: the world produces raw measurements, the calibration turns them into
costs in [1, 10], E-prop moves the delays of the cost layers, the planner reads the layers.
Learning is the one step of :mod:`spikenav.learning.step` (:func:`~spikenav.learning.step.learn_drive`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
from scipy.sparse.csgraph import connected_components

from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import STANDARD_LAYERS, Calibration, CostLayers
from spikenav.learning.costs import MEASURED, Costs, leg_costs
from spikenav.learning.explore import explore_goal
from spikenav.learning.step import LearnedTrial, learn_drive, pair_legs
from spikenav.learning.trainconfig import TrainConfig
from spikenav.model import Model
from spikenav.planners.base import PlanResult
from spikenav.robot.legs import DriveResult, LegReading

#: Layer name -> the world's expected cost per edge (for scoring a run).
Truth = dict[str, npt.NDArray[np.float64]]


class TrainingWorld(Protocol):
    """What the agent uses of a world (``docs/robot.md``): a map, a robot on it, drives."""

    graph: WaypointGraph
    robot_node: int

    @property
    def sim_time_s(self) -> float:
        """Simulated seconds so far."""
        ...

    def drive(self, nodes: Sequence[int]) -> DriveResult:
        """Drive the waypoints ``nodes`` and return the drive's visits and outcome."""
        ...


class TrialSink(Protocol):
    """An observer of each trial: the bag recorder, the MCAP log, the live Foxglove server."""

    def plan(self, trial: int, plan: PlanResult) -> None:
        """Observe the plan of trial ``trial`` before it is driven."""
        ...

    def trial(self, model: Model, plan: PlanResult, driven: list[int], drive: DriveResult) -> None:
        """Observe a finished trial: the model after learning, its plan, the driven waypoints and the drive."""
        ...


@dataclass
class TrialOutcome:
    """What one trial did: its route, the path planned and driven, and the score after learning.

    Examples
    --------
    >>> from spikenav.learning.trial import TrialOutcome
    >>> TrialOutcome(1, 0, 5, [0, 2, 5], [0, 2], True, 3.5, 90.0).timed_out
    True
    """

    trial: int
    start: int
    goal: int
    planned: list[int]
    driven: list[int]
    timed_out: bool
    mse_truth: float
    sim_seconds: float
    faults: dict[str, int] = field(default_factory=dict)


def mse_against_truth(layers: CostLayers, truth: Truth) -> float:
    """Mean squared error of the learned layers against the world's expected costs.

    Parameters
    ----------
    layers : CostLayers
        The learned layers.
    truth : dict of str to ndarray
        Layer -> expected cost per edge; layers missing from ``layers`` are skipped.

    Returns
    -------
    float
        The mean over layers of each layer's mean squared error (NaN: no layer in common).

    Examples
    --------
    >>> from spikenav.learning.trial import mse_against_truth
    >>> import numpy as np
    >>> from spikenav.core.layers import CostLayers
    >>> layers = CostLayers(3, ["current"])
    >>> mse_against_truth(layers, {"current": np.array([1.0, 3.0, 1.0])})
    1.3333333333333333
    """
    errs = [np.mean((layers[name] - truth[name]) ** 2) for name in truth if name in layers]
    return float(np.mean(errs)) if errs else float("nan")


def _visit_rows(graph: WaypointGraph, drive: DriveResult, learned: LearnedTrial) -> list[dict[str, Any]]:
    """The trial store's rows of the waypoints entered: the readings and the costs learned."""
    nodes, costs = learned.chain[1:], learned.costs
    cost_by_node = {n: {k: float(costs[k][i]) for k in MEASURED} for i, n in enumerate(nodes)}
    rows = []
    for v in drive.visits:
        r, c = graph.cell(v.node)
        cst = cost_by_node.get(int(v.node), {}) if v.reached else {}
        row = v.to_dict()
        row.update(
            {
                "row": r,
                "col": c,
                "reached": int(bool(v.reached)),
                "cost_current": cst.get("current"),
                "cost_obstacle": cst.get("obstacle"),
                "cost_slope": cst.get("slope"),
            }
        )
        rows.append(row)
    return rows


class Agent:
    """Plans, drives and learns in a world, one trial at a time.

    Parameters
    ----------
    world : TrainingWorld
        The simulator or the robot (see :mod:`spikenav.worlds`).
    model : Model
        The map being learned (updated in place).
    calibration : dict of str to Calibration
        Sensor -> cost mappings for ``current``, ``obstacle``, ``slope``.
    rng : numpy.random.Generator
        The agent's own random stream (goal selection).
    config : TrainConfig
        The run's settings (rule, rates, exploration).
    truth : dict of str to ndarray, optional
        The world's expected costs, to score each trial (``mse_truth``; NaN without).
    sinks : list of TrialSink, optional
        Observers of each trial (``plan(trial, plan)`` before the drive, ``trial(...)`` after learning).

    Examples
    --------
    >>> import numpy as np
    >>> from spikenav import Model
    >>> from spikenav.learning.trial import Agent
    >>> from spikenav.learning.trainconfig import TrainConfig
    >>> from spikenav.worlds import make_world
    >>> world = make_world("park", seed=0)
    >>> calibration = world.calibrate(n_drives=4)
    >>> start = world.reset()
    >>> config = TrainConfig(trials=1)
    >>> config.validate()
    >>> agent = Agent(world, Model(world.graph), calibration, np.random.default_rng(0), config)

    Not run here: a drive across the park takes seconds.

    >>> outcome, record, rows = agent.run_trial(1)  # doctest: +SKIP
    """

    def __init__(
        self,
        world: TrainingWorld,
        model: Model,
        calibration: dict[str, Calibration],
        rng: np.random.Generator,
        config: TrainConfig,
        truth: Truth | None = None,
        sinks: Sequence[TrialSink] | None = None,
    ) -> None:
        self.world, self.model, self.calibration, self.rng, self.config = world, model, calibration, rng, config
        self.truth = truth
        self.sinks = list(sinks or [])
        g = model.graph
        _, self._component = connected_components(
            g.to_csr_matrix(np.ones(g.n_edges)), directed=True, connection="strong"
        )

    def measurements(self, visits: Sequence[LegReading]) -> tuple[list[int], Costs]:
        """Costs in [1, 10] per reached waypoint with a waypoint rule's ``blocked = 1`` on arrival."""
        reached = [v for v in visits if v.reached]
        return [int(v.node) for v in reached], leg_costs(reached, self.calibration, "arrival")

    def paired(self, costs: Costs) -> Costs:
        """The costs each entered waypoint learns from (``eprop_legs``; :func:`~spikenav.learning.step.pair_legs`)."""
        return pair_legs(costs, self.config.eprop_legs)

    def learn(self, plan: PlanResult, start: int, drive: DriveResult) -> LearnedTrial:
        """The learning step of one drive of ``plan`` from ``start`` (:func:`spikenav.learning.step.learn_drive`)."""
        return learn_drive(
            self.model,
            plan,
            start,
            drive,
            self.calibration,
            rule=self.config.rule,
            delta=self.config.delta,
            tau=self.config.tau,
            legs=self.config.eprop_legs,
        )

    def plan_trial(self, trial: int) -> tuple[int, int, PlanResult]:
        """The trial's start (where the robot is), its goal (the exploration's draw) and the SWP plan."""
        g = self.model.graph
        start = int(self.world.robot_node)
        allowed = self._component == self._component[start]
        planner = self.model.planner("swp", STANDARD_LAYERS)
        goal = explore_goal(
            self.config.exploration or "released",
            g,
            start,
            self.rng,
            self.config.levy_beta,
            self.config.levy_scale,
            allowed=allowed,
        )
        try:
            return start, goal, planner.plan(start, goal)
        except NoPathError:  # cannot happen within a strongly connected component; kept for safety
            raise SpikenavError(f"trial {trial}: no path {g.cell(start)} -> {g.cell(goal)}") from None

    def run_trial(self, trial: int) -> tuple[TrialOutcome, dict[str, Any], list[dict[str, Any]]]:
        """Plan, drive and learn one trial.

        Returns
        -------
        outcome : TrialOutcome
        record : dict
            The trial store's row of the trial.
        visit_rows : list of dict
            The trial store's rows of the waypoints entered.
        """
        g = self.model.graph
        start, goal, plan = self.plan_trial(trial)
        for sink in self.sinks:
            sink.plan(trial, plan)
        drive = self.world.drive(plan.nodes)
        learned = self.learn(plan, start, drive)
        mse = mse_against_truth(self.model.layers, self.truth) if self.truth else float("nan")
        driven = [start] + [int(v.node) for v in drive.visits if v.reached]
        faults = drive.fault_counts()
        record: dict[str, Any] = {
            "start": start,
            "goal": goal,
            "planned_path": plan.path,
            "driven_path": [g.cell(n) for n in driven],
            "timed_out": int(bool(drive.timed_out)),
            "timeout_node": None if drive.timeout_node is None else int(drive.timeout_node),
            "delay_cost": int(plan.delay_cost),
            "normalized_cost": float(plan.normalized_cost),
            "spikes": int(plan.spikes),
            "sim_seconds": float(drive.seconds),
            "sim_time_s": float(self.world.sim_time_s),
            "mse_truth": mse,
            "faults": faults,
        }
        outcome = TrialOutcome(
            trial, start, goal, plan.nodes, driven, bool(drive.timed_out), mse, float(drive.seconds), faults
        )
        visit_rows = _visit_rows(g, drive, learned)
        for sink in self.sinks:
            sink.trial(self.model, plan, driven, drive)
        return outcome, record, visit_rows
