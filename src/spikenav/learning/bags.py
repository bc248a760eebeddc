"""Learning from recorded drives: bags in, a model and a per-leg table out.

For each bag: read the mapped topics into typed streams (:mod:`spikenav.formats.bags.read`), measure
every waypoint leg with the shared robot (:func:`spikenav.robot.replay.measure`), then, trial by
trial in driving order, plan the trial's start -> goal on the current model (the eligibility
of Eq. 6), calibrate the reached legs' readings into costs and apply E-prop (Eq. 5), exactly as
:class:`spikenav.learning.agent.Agent` does in the simulator. So learning from a bag that ``spikenav
train --bag`` wrote, starting from the run's starting model, ends with the run's model bytes.

* **Intent.** A trial is one plan (``nav_msgs/Path``), or one goal (``geometry_msgs/PoseStamped``,
  planned on the current model from the waypoint nearest the robot when the goal arrives). A leg
  not reached within the timeout (45 s) marks its waypoint blocked; a leg cut short by the next
  plan or goal is not learned. Without intent, legs run between waypoints the estimate came
  within reach of, a trial is a stretch between estimate resets, and only reached waypoints are
  learned (no timeouts: the note says so).
* **Calibration.** ``--calibration`` (a run's ``config.json`` or a JSON of calibrations), else
  the bag's calibration message, else the model's metadata, else fitted from the bag's own legs
  (mean +/- 2 sd, as the simulator calibrates; :mod:`spikenav.learning.bag_calibration`).

The per-leg table (CSV, or JSON when the name ends in ``.json``) has one row per leg
(:mod:`spikenav.learning.legtable`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from spikenav._util.atomic import write_text_atomic
from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import STANDARD_LAYERS, Calibration
from spikenav.formats.bags.read import BagData, read_bag
from spikenav.formats.bags.topics import BagError, TopicMap, load_topic_map
from spikenav.learning import eprop
from spikenav.learning.bag_calibration import choose_calibration, load_calibration
from spikenav.learning.costs import Costs
from spikenav.learning.legtable import TABLE_FIELDS, LegRow, leg_row, table_rows
from spikenav.learning.step import learn_trial
from spikenav.model import Model, load
from spikenav.planners.base import PlanResult
from spikenav.robot.params import RobotConfig, RobotConfigError
from spikenav.robot.replay import MeasuredLeg, ReplayState, handled_note, measure
from spikenav.robot.state import EX, EY
from spikenav.robot.status import LegStatus
from spikenav.robot.streams import PlanStream


class BagSink(Protocol):
    """An observer of bag learning (e.g. an MCAP log): each trial learned (``bag(graph, data)`` optional)."""

    def trial(self, model: Model, plan: PlanResult, driven: list[int], legs: list[MeasuredLeg]) -> None: ...


@dataclass
class LearnSummary:
    """What ``learn-bag`` did.

    Examples
    --------
    >>> from spikenav.learning.bags import LearnSummary
    >>> s = LearnSummary(["a.bag"], 2, 5, 4, 1, 0, 60.0, 0.5, "m.npz", "m.legs.csv", "model metadata", True)
    >>> s.to_dict()["reached"]
    4
    """

    bags: list[str]
    trials: int
    legs: int
    reached: int
    timeouts: int
    abandoned: int
    duration_s: float
    wall_s: float
    model: str
    table: str
    calibration: str
    intent: bool
    notes: list[str] = field(default_factory=list)
    messages: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return asdict(self)


@dataclass
class _BagDrive:
    """One bag read and measured: its data, its legs, whether it holds plans, the robot's settings."""

    data: BagData
    legs: list[MeasuredLeg]
    intent: bool
    robot: RobotConfig

    @property
    def goals_as_intent(self) -> bool:
        """No plans, but goals: each goal is a trial planned on the current model."""
        return not self.intent and len(self.data.goals[0]) > 0


def _read_bags(
    bags: Sequence[str | Path], tmap: TopicMap, graph: WaypointGraph, sink: BagSink | None, notes: list[str]
) -> list[_BagDrive]:
    """Read and measure every bag (the legs as the robot would have ended them); notes on what each lacks.

    Refuses bags in which no leg reached a waypoint (they do not drive on this map).
    """
    drives = []
    for bag in bags:
        data = read_bag(bag, tmap, graph)
        try:
            rc = tmap.robot_config(RobotConfig.from_dict({**RobotConfig().to_dict(), **data.robot}))
        except RobotConfigError as exc:
            raise BagError(f"{bag}: its robot settings are not usable ({exc})") from None
        intent = len(data.streams.plan) > 0
        legs = measure(
            data.streams, rc, graph.xy, intent=intent, state=ReplayState(), imu_upside_down=tmap.imu_upside_down
        )
        if sink is not None and hasattr(sink, "bag"):
            sink.bag(graph, data)
        drives.append(_BagDrive(data, legs, intent, rc))
        notes += [f"{bag}: {n}" for n in data.notes] + [f"{bag}: {n}" for n in [handled_note(legs)] if n]
        if not intent and not len(data.goals[0]):
            notes.append(f"{bag}: no planned path (intent) in the bag: only reached waypoints are learned, no timeouts")
    if not any(leg.status == LegStatus.REACHED for d in drives for leg in d.legs):
        raise BagError(
            "no fix came within reach of any waypoint of the model: the bag does not drive on this map "
            "(check the topic mapping and [frame] origin)"
        )
    return drives


class _BagLearner:
    """The learning step trial by trial on one model, and the per-leg table it writes."""

    def __init__(
        self,
        model: Model,
        calibration: dict[str, Calibration],
        rule: str,
        tau: float,
        delta: float,
        sink: BagSink | None,
        on_trial: Callable[[int], None] | None,
        notes: list[str],
    ) -> None:
        self.model, self.calibration, self.rule, self.tau, self.delta = model, calibration, rule, tau, delta
        self.sink, self.on_trial, self.notes = sink, on_trial, notes
        self.rows: list[LegRow] = []
        self.trials = 0

    def plan(self, start: int, goal: int, where: str) -> PlanResult | None:
        """A planner per trial, as the agent makes one: it reads the delays learned so far (None: no path)."""
        g = self.model.graph
        try:
            plan: PlanResult = self.model.planner("swp", STANDARD_LAYERS).plan(start, goal)
            return plan
        except NoPathError:
            self.notes.append(f"{where}: no path {g.cell(start)} -> {g.cell(goal)} on the model")
            return None

    def learn(
        self,
        data: BagData,
        trial: int,
        legs: list[MeasuredLeg],
        start: int,
        goal: int,
        recorded: npt.NDArray[np.int64] | None = None,
        plan: PlanResult | None = None,
    ) -> None:
        """E-prop for one trial's legs (as the agent's run_trial); its table rows."""
        learned = [leg for leg in legs if leg.status == LegStatus.REACHED]
        timeout = next((leg for leg in legs if leg.status == LegStatus.TIMED_OUT), None)
        costs: Costs = {}
        if start != goal and (learned or timeout is not None):
            if plan is None:
                plan = self.plan(start, goal, f"{data.path}: trial {trial}")
            if plan is not None:
                if recorded is not None and list(plan.nodes) != [int(v) for v in recorded]:
                    self.notes.append(
                        f"{data.path}: trial {trial}: the recorded plan differs from the model's plan "
                        f"(the starting model is not the one the robot planned with)"
                    )
                step = learn_trial(
                    self.model,
                    plan,
                    start,
                    [leg.reading for leg in learned],
                    self.calibration,
                    rule=self.rule,
                    delta=self.delta,
                    tau=self.tau,
                    timeout=timeout.reading if timeout is not None else None,
                )
                costs = step.costs
                self.trials += 1
                if self.sink is not None:
                    self.sink.trial(self.model, plan, step.chain, legs)
        self._add_rows(data, trial, legs, learned, costs)
        if self.on_trial:
            self.on_trial(self.trials)

    def _add_rows(
        self, data: BagData, trial: int, legs: list[MeasuredLeg], learned: list[MeasuredLeg], costs: Costs
    ) -> None:
        pos = {id(leg): k for k, leg in enumerate(learned)}
        for leg in legs:
            i = pos.get(id(leg)) if costs else None
            self.rows.append(leg_row(str(data.path), trial, leg, self.model.graph, costs, i))

    def learn_recorded(self, drive: _BagDrive) -> list[MeasuredLeg]:
        """The trials of a bag measured as recorded: each plan, or each stretch between estimate resets."""
        by_trial: dict[int, list[MeasuredLeg]] = {}
        for leg in drive.legs:
            by_trial.setdefault(leg.trial, []).append(leg)
        for trial in sorted(by_trial):
            legs = by_trial[trial]
            if drive.intent:
                nodes = drive.data.streams.plan.plan(trial)
                self.learn(drive.data, trial, legs, int(nodes[0]), int(nodes[-1]), recorded=nodes)
            else:
                self.learn(drive.data, trial, legs, legs[0].reading.from_node, legs[-1].reading.node)
        return drive.legs

    def learn_goals(self, drive: _BagDrive) -> list[MeasuredLeg]:
        """Goals as intent: each goal message starts a trial planned on the current model from the
        waypoint nearest the robot's estimate; its legs are measured with that plan, then learned.
        """
        data, g = drive.data, self.model.graph
        times, goals = data.goals
        state = ReplayState()
        measure(data.streams.window(None, int(times[0])), drive.robot, g.xy, intent=True, state=state)
        out = []
        for k in range(len(times)):
            t1 = int(times[k + 1]) if k + 1 < len(times) else None
            w = data.streams.window(int(times[k]), t1)
            x, y = state.R[EX], state.R[EY]
            if state.clk[3] == 0:  # not placed yet: the goal's first fix says where the robot is
                ok = np.flatnonzero(np.isfinite(w.fix.x) & np.isfinite(w.fix.y))
                if len(ok):
                    x, y = w.fix.x[ok[0]], w.fix.y[ok[0]]
            start = int(np.argmin(np.hypot(g.xy[:, 0] - x, g.xy[:, 1] - y)))
            goal = int(goals[k])
            plan = self.plan(start, goal, f"{data.path}: goal {k}") if start != goal else None
            if plan is not None:
                w.plan = PlanStream(
                    t=np.array([int(times[k])], np.int64),
                    offsets=np.array([0, len(plan.nodes)], np.int64),
                    nodes=np.asarray(plan.nodes, np.int64),
                )
            legs = measure(w, drive.robot, g.xy, intent=True, state=state)
            for leg in legs:
                leg.trial = k
            if plan is not None:
                self.learn(data, k, legs, start, goal, plan=plan)
            out += legs
        return out


def _summary(
    bags: Sequence[str | Path],
    drives: list[_BagDrive],
    all_legs: list[MeasuredLeg],
    trials: int,
    wall_s: float,
    saved: Path,
    table: Path,
    cal_src: str,
    notes: list[str],
) -> LearnSummary:
    """What :func:`learn_from_bags` did: the legs by how they ended, the bags' time and messages."""
    msgs: dict[str, int] = {}
    for d in drives:
        for k, v in d.data.messages.items():
            msgs[k] = msgs.get(k, 0) + v
    return LearnSummary(
        bags=[str(b) for b in bags],
        trials=trials,
        legs=len(all_legs),
        reached=sum(leg.status == LegStatus.REACHED for leg in all_legs),
        timeouts=sum(leg.status == LegStatus.TIMED_OUT for leg in all_legs),
        abandoned=sum(leg.status == LegStatus.ABANDONED for leg in all_legs),
        duration_s=float(sum(d.data.duration_s for d in drives)),
        wall_s=wall_s,
        model=str(saved),
        table=str(table),
        calibration=cal_src,
        intent=any(d.intent or d.goals_as_intent for d in drives),
        notes=notes,
        messages=msgs,
    )


def learn_from_bags(
    bags: Sequence[str | Path],
    model: str | Path,
    out: str | Path,
    topics: str | Path | None = None,
    table: str | Path | None = None,
    calibration: str | Path | None = None,
    tau: float = eprop.TAU,
    delta: float = eprop.DELTA,
    sink: BagSink | None = None,
    on_trial: Callable[[int], None] | None = None,
    rule: str | None = None,
) -> LearnSummary:
    """Learn a model from bags (see the module notes).

    Parameters
    ----------
    bags : sequence of str or Path
        ``.bag`` files, ROS 2 bag directories.
    model : str or Path
        The starting model file.
    out : str or Path
        The learned model file (written atomically).
    topics : str or Path, optional
        TOML topic mapping (:mod:`spikenav.formats.bags.topics`); None: the defaults.
    table : str or Path, optional
        The per-leg table (default: ``out`` with ``.legs.csv``).
    calibration : str or Path, optional
        A run's ``config.json`` or a calibration JSON.
    tau, delta : float
        E-prop's eligibility time constant and learning rate.
    sink : BagSink, optional
        An object with ``trial(model, plan, driven, legs)`` (e.g. an MCAP log).
    on_trial : callable, optional
        Progress callback (trials done).
    rule : str, optional
        The learning step's rule (:data:`spikenav.learning.rules.RULES`); default: the one
        the starting model's run trained with (``meta["eprop_rule"]``), else ``"text"``, bag
        learning's reading so far (``"driven"`` is the authors' training rule).

    Returns
    -------
    LearnSummary

    Raises
    ------
    BagError
        A bag or mapping that cannot be used, or no leg that reached a waypoint.

    Examples
    --------
    Not run here: needs a recorded bag.

    >>> learn_from_bags(["run.bag"], "start.npz", "learned.npz")  # doctest: +SKIP
    """
    t_wall = time.perf_counter()
    out = Path(out)
    table = Path(table) if table is not None else out.with_name(out.name.removesuffix(".npz") + ".legs.csv")
    tmap = load_topic_map(topics)
    if not bags:
        raise BagError("give at least one bag")
    m = load(model)
    given = load_calibration(calibration) if calibration is not None else None
    notes: list[str] = []
    drives = _read_bags(bags, tmap, m.graph, sink, notes)
    cal, cal_src = choose_calibration(
        given, [d.data for d in drives], [leg for d in drives for leg in d.legs], m.meta, notes
    )
    learner = _BagLearner(m, cal, rule or str(m.meta.get("eprop_rule") or "text"), tau, delta, sink, on_trial, notes)
    all_legs = [
        leg for d in drives for leg in (learner.learn_goals(d) if d.goals_as_intent else learner.learn_recorded(d))
    ]
    m.meta["trials"] = int(m.meta.get("trials", 0)) + learner.trials
    write_text_atomic(table, table_rows(learner.rows, table))
    saved = m.save(out)
    return _summary(bags, drives, all_legs, learner.trials, time.perf_counter() - t_wall, saved, table, cal_src, notes)


__all__ = ["BagError", "LearnSummary", "SpikenavError", "TABLE_FIELDS", "learn_from_bags", "table_rows"]
