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
  (mean +/- 2 sd, as the simulator calibrates).

The per-leg table (CSV, or JSON when the name ends in ``.json``) has one row per leg::

    bag, trial, from_row, from_col, to_row, to_col, t0_s, seconds, ticks, status (reached /
    timeout / abandoned), timeout (0/1), current_A, obstacle_fraction, slope_rad,
    cost_current, cost_obstacle, cost_slope, learned (0/1)
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from spikenav._util.atomic import write_text_atomic
from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.core.layers import STANDARD_LAYERS, Calibration
from spikenav.formats.bags.read import read_bag
from spikenav.formats.bags.topics import BagError, load_topic_map
from spikenav.learning import eprop
from spikenav.learning.step import learn_trial as learn_step
from spikenav.model import load
from spikenav.robot.params import RobotConfig, RobotConfigError
from spikenav.robot.replay import ABANDONED, REACHED, TIMED_OUT, ReplayState, handled_note, measure

MEASURED = ("current", "obstacle", "slope")
TABLE_FIELDS = ("bag", "trial", "from_row", "from_col", "to_row", "to_col", "t0_s", "seconds", "ticks", "status",
                "timeout", "current_A", "obstacle_fraction", "slope_rad", "cost_current", "cost_obstacle",
                "cost_slope", "learned")
_STATUS = {REACHED: "reached", TIMED_OUT: "timeout", ABANDONED: "abandoned"}


@dataclass
class LearnSummary:
    """What ``learn-bag`` did."""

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
    messages: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def _load_calibration(path) -> dict[str, Calibration]:
    try:
        raw = json.loads(Path(path).read_text())
        raw = raw.get("calibration", raw)
        return {k: Calibration(**raw[k]) for k in MEASURED}
    except OSError as exc:
        raise BagError(f"cannot read calibration {path}: {exc.strerror or exc}") from None
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise BagError(f"{path} holds no calibration of current, obstacle and slope ({exc})") from None


def table_rows(rows: list[dict], path: Path) -> str:
    """The per-leg table as CSV or JSON text (by ``path``'s suffix)."""
    if path.suffix.lower() == ".json":
        return json.dumps({"format": "spikenav-legs", "version": 1, "fields": list(TABLE_FIELDS), "legs": rows},
                          indent=1, allow_nan=False, default=lambda v: None) + "\n"
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=TABLE_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return buf.getvalue()


def _finite(v):
    return None if v is None or not math.isfinite(v) else float(v)


def learn_from_bags(bags, model: str | Path, out: str | Path, topics: str | Path | None = None,
                    table: str | Path | None = None, calibration: str | Path | None = None,
                    tau: float = eprop.TAU, delta: float = eprop.DELTA, sink=None,
                    on_trial: Callable[[int], None] | None = None, rule: str | None = None) -> LearnSummary:
    """Learn a model from bags (see the module notes).

    Parameters
    ----------
    bags : sequence of paths (``.bag`` files, ROS 2 bag directories)
    model : the starting model file; out : the learned model file (written atomically)
    topics : TOML topic mapping (:mod:`spikenav.formats.bags.topics`); None: the defaults
    table : the per-leg table (default: ``out`` with ``.legs.csv``)
    calibration : a run's ``config.json`` or a calibration JSON
    tau, delta : E-prop's eligibility time constant and learning rate
    rule : the learning step's rule (:data:`spikenav.learning.rules.RULES`); default: the one
        the starting model's run trained with (``meta["eprop_rule"]``), else ``"text"``, bag
        learning's reading so far (``"driven"`` is the authors' training rule)
    sink : optional object with ``trial(model, plan, driven, legs)`` (e.g. an MCAP log)
    on_trial : progress callback (trials done)

    Raises
    ------
    BagError
        A bag or mapping that cannot be used, or no leg that reached a waypoint.
    """
    t_wall = time.perf_counter()
    out = Path(out)
    table = Path(table) if table is not None else out.with_name(out.name.removesuffix(".npz") + ".legs.csv")
    tmap = load_topic_map(topics)
    if not bags:
        raise BagError("give at least one bag")
    m = load(model)
    g = m.graph
    cal = _load_calibration(calibration) if calibration is not None else None
    cal_src = "--calibration" if cal is not None else ""
    datas, all_legs, notes = [], [], []
    intent_any = False
    for bag in bags:
        data = read_bag(bag, tmap, g)
        try:
            rc = tmap.robot_config(RobotConfig.from_dict({**RobotConfig().to_dict(), **data.robot}))
        except RobotConfigError as exc:
            raise BagError(f"{bag}: its robot settings are not usable ({exc})") from None
        intent = len(data.streams.plan) > 0
        if not intent and len(data.goals[0]):
            intent_any = True
        intent_any |= intent
        legs = measure(data.streams, rc, g.xy, intent=intent, state=ReplayState(), imu_upside_down=tmap.imu_upside_down)
        if sink is not None and hasattr(sink, "bag"):
            sink.bag(g, data)
        datas.append((data, legs, intent, rc))
        notes += [f"{bag}: {n}" for n in data.notes] + [f"{bag}: {n}" for n in [handled_note(legs)] if n]
        if not intent and not len(data.goals[0]):
            notes.append(f"{bag}: no planned path (intent) in the bag: only reached waypoints are learned, "
                         f"no timeouts")
        if cal is None and data.calibration is not None:
            cal, cal_src = data.calibration, f"{bag} (calibration message)"
        all_legs += legs
    if not any(leg.status == REACHED for leg in all_legs):
        raise BagError("no fix came within reach of any waypoint of the model: the bag does not drive on this map "
                       "(check the topic mapping and [frame] origin)")
    if cal is None and isinstance(m.meta.get("calibration"), dict):
        try:
            cal = {k: Calibration(**m.meta["calibration"][k]) for k in MEASURED}
            cal_src = "model metadata"
        except (KeyError, TypeError):
            cal = None
    if cal is None:
        from spikenav.worlds.park.calibration import fit_calibration

        r = [leg.reading for leg in all_legs if leg.status == REACHED and leg.reading.ticks]
        cur = [x.current_mean_A for x in r if math.isfinite(x.current_mean_A)]
        slo = [x.slope_mean_rad for x in r if math.isfinite(x.slope_mean_rad)]
        obs = [x.obstacle_fraction for x in r if math.isfinite(x.obstacle_fraction)]
        if min(len(cur), len(slo), len(obs)) < 2:
            raise BagError("no calibration given and fewer than two measured legs to fit one (--calibration)")
        cal = fit_calibration(cur, obs, slo)
        cal_src = "fitted to the bags' legs"
        notes.append("calibration fitted to the bags' own legs (mean +/- 2 sd)")
    rows, counter = [], [0]
    rule = rule or str(m.meta.get("eprop_rule") or "text")

    def learn_trial(data, trial, tl, start, goal, recorded=None, plan=None):
        """E-prop for one trial's legs (as the agent's run_trial); its table rows."""
        learned = [leg for leg in tl if leg.status == REACHED]
        timeout = next((leg for leg in tl if leg.status == TIMED_OUT), None)
        costs = {}
        if start != goal and (learned or timeout is not None):
            if plan is None:
                try:  # a planner per trial, as the agent makes one: it reads the delays learned so far
                    plan = m.planner("swp", STANDARD_LAYERS).plan(start, goal)
                except NoPathError:
                    notes.append(f"{data.path}: trial {trial}: no path {g.cell(start)} -> {g.cell(goal)} on the model")
            if plan is not None:
                if recorded is not None and list(plan.nodes) != [int(v) for v in recorded]:
                    notes.append(f"{data.path}: trial {trial}: the recorded plan differs from the model's plan "
                                 f"(the starting model is not the one the robot planned with)")
                step = learn_step(m, plan, start, [leg.reading for leg in learned], cal, rule=rule, delta=delta,
                                   tau=tau, timeout=timeout.reading if timeout is not None else None)
                ent, costs = step.chain[1:], step.costs
                counter[0] += 1
                if sink is not None:
                    sink.trial(m, plan, [start] + ent, tl)
        pos = {id(leg): k for k, leg in enumerate(learned)}
        for leg in tl:
            r = leg.reading
            i = pos.get(id(leg)) if costs else None
            fr, fc_ = g.cell(r.from_node)
            tr, tc = g.cell(r.node)
            rows.append({
                "bag": str(data.path), "trial": int(trial), "from_row": fr, "from_col": fc_, "to_row": tr,
                "to_col": tc, "t0_s": leg.t0_ns / 1e9, "seconds": r.seconds, "ticks": r.ticks,
                "status": _STATUS[leg.status], "timeout": int(leg.status == TIMED_OUT),
                "current_A": _finite(r.current_mean_A), "obstacle_fraction": _finite(r.obstacle_fraction),
                "slope_rad": _finite(r.slope_mean_rad),
                "cost_current": _finite(costs["current"][i]) if i is not None else None,
                "cost_obstacle": _finite(costs["obstacle"][i]) if i is not None else None,
                "cost_slope": _finite(costs["slope"][i]) if i is not None else None,
                "learned": int(bool(costs) and leg.status != ABANDONED),
            })
        if on_trial:
            on_trial(counter[0])

    final_legs = []
    for data, legs, intent, rc in datas:
        if not intent and len(data.goals[0]):
            legs = _goal_trials(data, rc, g, m, learn_trial, notes)
            final_legs += legs
            continue
        final_legs += legs
        by_trial: dict[int, list] = {}
        for leg in legs:
            by_trial.setdefault(leg.trial, []).append(leg)
        for trial in sorted(by_trial):
            tl = by_trial[trial]
            if intent:
                nodes = data.streams.plan.plan(trial)
                learn_trial(data, trial, tl, int(nodes[0]), int(nodes[-1]), recorded=nodes)
            else:
                learn_trial(data, trial, tl, tl[0].reading.from_node, tl[-1].reading.node)
    all_legs = final_legs
    n_trials = counter[0]
    m.meta["trials"] = int(m.meta.get("trials", 0)) + n_trials
    write_text_atomic(table, table_rows(rows, table))
    saved = m.save(out)
    msgs: dict = {}
    for data, *_ in datas:
        for k, v in data.messages.items():
            msgs[k] = msgs.get(k, 0) + v
    return LearnSummary(
        bags=[str(b) for b in bags], trials=n_trials, legs=len(all_legs),
        reached=sum(leg.status == REACHED for leg in all_legs), timeouts=sum(leg.status == TIMED_OUT for leg in all_legs),
        abandoned=sum(leg.status == ABANDONED for leg in all_legs),
        duration_s=float(sum(d.duration_s for d, *_ in datas)), wall_s=time.perf_counter() - t_wall, model=str(saved),
        table=str(table), calibration=cal_src, intent=intent_any, notes=notes, messages=msgs)


def _goal_trials(data, rc, g, m, learn_trial, notes) -> list:
    """Goals as intent: each goal message starts a trial planned on the current model from the
    waypoint nearest the robot's estimate; its legs are measured with that plan, then learned.
    """
    from spikenav.robot.state import EX, EY
    from spikenav.robot.streams import PlanStream

    times, goals = data.goals
    state = ReplayState()
    measure(data.streams.window(None, int(times[0])), rc, g.xy, intent=True, state=state)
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
        plan = None
        if start != goal:
            try:
                plan = m.planner("swp", STANDARD_LAYERS).plan(start, goal)
            except NoPathError:
                notes.append(f"{data.path}: goal {k}: no path {g.cell(start)} -> {g.cell(goal)} on the model")
        if plan is not None:
            w.plan = PlanStream(t=[int(times[k])], offsets=[0, len(plan.nodes)], nodes=plan.nodes)
        legs = measure(w, rc, g.xy, intent=True, state=state)
        for leg in legs:
            leg.trial = k
        if plan is not None:
            learn_trial(data, k, legs, start, goal, plan=plan)
        out += legs
    return out


__all__ = ["LearnSummary", "learn_from_bags", "BagError", "SpikenavError"]
