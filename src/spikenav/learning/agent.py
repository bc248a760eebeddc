"""The continual-learning loop: Levy-flight goal -> SWP plan -> drive -> measure -> E-prop.

Data flows one way: the world produces raw measurements, the calibration turns them into
costs in [1, 10], E-prop moves the delays of the cost layers, the planner reads the layers.

A training run lives in a directory::

    RUN/config.json              settings, calibration (JSON)
    RUN/truth.npz                the world's expected cost per edge and layer (for scoring)
    RUN/checkpoints/trial_NNNN.npz   model after trial N; its metadata holds the RNG and
                                 world state, so a run resumes bit for bit
    RUN/model.npz                the final model (``spikenav.load``)
    RUN/trials.sqlite            one row per trial and per waypoint entered
    RUN/.lock                    held (``flock``) while a process trains in RUN

One seed drives everything: it is split (``numpy.random.SeedSequence``) into the world's
stream and the agent's (goal selection) stream. The same seed gives the same run, and a run
resumed from any checkpoint ends with the same bytes in ``model.npz``.

Learning is the one step of :mod:`spikenav.learning.step`, with the rule ``eprop_rule``
(:data:`spikenav.learning.rules.RULES`; default ``"driven"``, the rule of the authors' 350
training trials: only the driven edges move, each leg with its source waypoint's trace, and
the blocked layer only on a timeout, toward 10). With the waypoint rules (``"text"``,
``"incoming"``) a waypoint entered also measures ``blocked = 1`` and a timeout moves the
blocked delays into the waypoint not reached (docs/modelling.md "E-prop: the three readings").
``eprop_legs = "previous"`` makes each waypoint learn the leg before's costs. Goals are drawn
by ``exploration`` (:data:`spikenav.learning.explore.EXPLORATIONS`; default the released per-coordinate
flight). ``eprop_trace`` is the deprecated former name of the rule (``"released"`` =
``"incoming"``); a run saved before ``eprop_rule`` existed resumes with the rule and the
isotropic exploration it was started with.

Crash safety. Every file is written atomically (:mod:`spikenav._util.atomic`) and each trial is
one SQLite transaction, so a run killed at any moment (SIGKILL included) leaves whole files.
After each trial the store row is committed first and the checkpoint written second. The
store is the record of completed trials, the checkpoint the learning state after one: on
resume the run continues from the newest checkpoint the store covers, drops store rows after
it (a kill between the two writes leaves one) and re-runs those trials, which the seed makes
identical. So no completed trial is lost and the final ``model.npz`` is byte-identical to an
uninterrupted run's. Temporary files of a killed writer are removed on resume, and a lock
keeps a second process from training in the same directory at once.

Sensor faults (``TrainConfig.faults``, :class:`spikenav.worlds.SensorFaults`) are injected in
the world; each trial row records its fault and handling counts.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from spikenav._util.atomic import write_text_atomic
from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.core.layers import STANDARD_LAYERS, Calibration, CostLayers
from spikenav.core.limits import MAX_TRIALS
from spikenav.learning import eprop
from spikenav.learning.costs import MEASURED, leg_costs
from spikenav.learning.explore import EXPLORATIONS, LEVY_BETA, LEVY_SCALE_WAYPOINTS, explore_goal
from spikenav.learning.rules import RULES
from spikenav.learning.step import LEGS, learn_trial, pair_legs
from spikenav.model import Model
from spikenav.runs.folder import (  # noqa: F401
    RunError,
    latest_checkpoint,
    load_truth,
    open_run_folder,
    read_run_config,
    restore_checkpoint,
    run_lock,
)
from spikenav.runs.folder import checkpoint_path as _checkpoint_path
from spikenav.runs.folder import save_truth as _save_truth
from spikenav.runs.trialstore import TrialStore
from spikenav.worlds.park.faults import SensorFaults

#: Which leg's costs a waypoint entered learns from: its own, or the one before.
EPROP_LEGS = LEGS
#: The deprecated ``eprop_trace`` names -> rules.
TRACE_RULES = {"text": "text", "released": "incoming"}


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


@dataclass
class TrainConfig:
    """Settings of one training run (saved in ``RUN/config.json``)."""

    world: str = "park"
    trials: int = 350
    seed: int = 0
    calibration_drives: int = 40
    delta: float = eprop.DELTA
    tau: float = eprop.TAU
    levy_beta: float = LEVY_BETA
    levy_scale: float = LEVY_SCALE_WAYPOINTS
    world_overrides: dict = field(default_factory=dict)
    #: Sensor faults to inject, as :meth:`spikenav.worlds.SensorFaults.to_dict` (``{}``: none).
    faults: dict = field(default_factory=dict)
    #: Deprecated name of the rule (``"text"``, ``"released"`` = ``"incoming"``); None: not given.
    eprop_trace: str | None = None
    #: Which leg's costs a waypoint learns from (:data:`EPROP_LEGS`): ``"own"`` or ``"previous"``.
    eprop_legs: str = "own"
    #: The E-prop rule (:data:`spikenav.learning.rules.RULES`); None: from ``eprop_trace``, else ``"driven"``.
    eprop_rule: str | None = None
    #: Goal selection (:data:`spikenav.learning.explore.EXPLORATIONS`); None: ``"released"`` (``"isotropic"``
    #: for a run saved before this setting existed, i.e. with ``eprop_trace`` and no ``eprop_rule``).
    exploration: str | None = None

    def validate(self) -> None:
        """Refuse settings no run can use.

        Raises
        ------
        RunError
            Negative or absurd counts, a seed numpy rejects, a learning rate outside (0, 1],
            a non-positive or infinite tau, an unknown E-prop rule, trace, leg pairing or exploration.
            Resolves ``eprop_rule`` and ``exploration`` when they are None.
        FaultConfigError
            Malformed ``faults``.
        """
        if not _is_int(self.trials) or not 1 <= self.trials <= MAX_TRIALS:
            raise RunError(f"--trials must be an integer in [1, {MAX_TRIALS}], got {self.trials!r}")
        if not _is_int(self.seed) or not 0 <= self.seed < 2**63:
            raise RunError(f"--seed must be an integer in [0, 2**63), got {self.seed!r}")
        if not _is_int(self.calibration_drives) or not 2 <= self.calibration_drives <= 10_000:
            raise RunError("calibration needs between 2 and 10000 drives")
        if not (0.0 < float(self.delta) <= 1.0):
            raise RunError(f"the learning rate delta must be in (0, 1], got {self.delta!r}")
        if not (0.0 < float(self.tau) < float("inf")):
            raise RunError(f"the eligibility time constant tau must be positive and finite, got {self.tau!r}")
        if self.eprop_trace is not None and self.eprop_trace not in TRACE_RULES:
            raise RunError(f"--eprop-trace must be one of {', '.join(TRACE_RULES)}, got {self.eprop_trace!r}")
        saved_before_rules = self.eprop_trace is not None and self.eprop_rule is None
        if self.eprop_rule is None:
            self.eprop_rule = TRACE_RULES.get(self.eprop_trace, "driven")
        if self.exploration is None:
            self.exploration = "isotropic" if saved_before_rules else "released"
        if self.eprop_rule not in RULES:
            raise RunError(f"--eprop-rule must be one of {', '.join(RULES)}, got {self.eprop_rule!r}")
        if self.exploration not in EXPLORATIONS:
            raise RunError(f"--exploration must be one of {', '.join(EXPLORATIONS)}, got {self.exploration!r}")
        if self.eprop_legs not in EPROP_LEGS:
            raise RunError(f"--eprop-legs must be one of {', '.join(EPROP_LEGS)}, got {self.eprop_legs!r}")
        SensorFaults.from_dict(self.faults)


@dataclass
class TrialOutcome:
    trial: int
    start: int
    goal: int
    planned: list[int]
    driven: list[int]
    timed_out: bool
    mse_truth: float
    sim_seconds: float
    faults: dict = field(default_factory=dict)


def mse_against_truth(layers: CostLayers, truth: dict[str, np.ndarray]) -> float:
    """Mean squared error of the learned layers against the world's expected costs."""
    errs = [np.mean((layers[name] - truth[name]) ** 2) for name in truth if name in layers]
    return float(np.mean(errs)) if errs else float("nan")


class Agent:
    """Plans, drives and learns in a world, one trial at a time.

    Parameters
    ----------
    world : the simulator (see :mod:`spikenav.worlds`).
    model : the map being learned (updated in place).
    calibration : sensor -> cost mappings for ``current``, ``obstacle``, ``slope``.
    rng : the agent's own random stream (goal selection).
    """

    def __init__(self, world, model: Model, calibration: dict[str, Calibration], rng: np.random.Generator,
                 config: TrainConfig, truth: dict[str, np.ndarray] | None = None, sinks: list | None = None):
        self.world, self.model, self.calibration, self.rng, self.config = world, model, calibration, rng, config
        self.truth = truth
        #: Observers of each trial (``plan(trial, plan)`` before the drive, ``trial(...)`` after
        #: learning): the bag recorder, the MCAP log, the live Foxglove server.
        self.sinks = list(sinks or [])
        from scipy.sparse.csgraph import connected_components

        g = model.graph
        _, self._component = connected_components(g.to_csr_matrix(np.ones(g.n_edges)), directed=True, connection="strong")

    def measurements(self, visits) -> tuple[list[int], dict[str, np.ndarray]]:
        """Costs in [1, 10] per reached waypoint with a waypoint rule's ``blocked = 1`` on arrival."""
        reached = [v for v in visits if v.reached]
        return [int(v.node) for v in reached], leg_costs(reached, self.calibration, "arrival")

    def paired(self, costs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The costs each entered waypoint learns from (``eprop_legs``; :func:`~spikenav.learning.step.pair_legs`)."""
        return pair_legs(costs, self.config.eprop_legs)

    def learn(self, plan, start: int, drive):
        """The learning step of one drive of ``plan`` from ``start`` (:func:`spikenav.learning.step.learn_trial`)."""
        reached = [v for v in drive.visits if v.reached]
        timeout = next((v for v in drive.visits if not v.reached and int(v.node) == drive.timeout_node), None) \
            if drive.timed_out else None
        rule = self.config.eprop_rule or TRACE_RULES.get(self.config.eprop_trace, "driven")
        return learn_trial(self.model, plan, start, reached, self.calibration, rule=rule, delta=self.config.delta,
                           tau=self.config.tau, timeout=timeout,
                           timeout_node=drive.timeout_node if drive.timed_out else None, legs=self.config.eprop_legs)

    def run_trial(self, trial: int) -> tuple[TrialOutcome, dict, list[dict]]:
        g = self.model.graph
        start = int(self.world.robot_node)
        allowed = self._component == self._component[start]
        planner = self.model.planner("swp", STANDARD_LAYERS)
        goal = explore_goal(self.config.exploration or "released", g, start, self.rng, self.config.levy_beta,
                            self.config.levy_scale, allowed=allowed)
        try:
            plan = planner.plan(start, goal)
        except NoPathError:  # cannot happen within a strongly connected component; kept for safety
            raise SpikenavError(f"trial {trial}: no path {g.cell(start)} -> {g.cell(goal)}") from None
        for sink in self.sinks:
            sink.plan(trial, plan)
        drive = self.world.drive(plan.nodes)
        learned = self.learn(plan, start, drive)
        nodes, costs = learned.chain[1:], learned.costs
        mse = mse_against_truth(self.model.layers, self.truth) if self.truth else float("nan")
        driven = [start] + [int(v.node) for v in drive.visits if v.reached]
        cost_by_node = {n: {k: float(costs[k][i]) for k in MEASURED} for i, n in enumerate(nodes)}
        visit_rows = []
        for v in drive.visits:
            r, c = g.cell(v.node)
            cst = cost_by_node.get(int(v.node), {}) if v.reached else {}
            row = v.to_dict()
            row.update({"row": r, "col": c, "reached": int(bool(v.reached)),
                        "cost_current": cst.get("current"), "cost_obstacle": cst.get("obstacle"), "cost_slope": cst.get("slope")})
            visit_rows.append(row)
        record = {
            "start": start, "goal": goal, "planned_path": plan.path, "driven_path": [g.cell(n) for n in driven],
            "timed_out": int(bool(drive.timed_out)), "timeout_node": None if drive.timeout_node is None else int(drive.timeout_node),
            "delay_cost": int(plan.delay_cost), "normalized_cost": float(plan.normalized_cost), "spikes": int(plan.spikes),
            "sim_seconds": float(drive.seconds), "sim_time_s": float(self.world.sim_time_s), "mse_truth": mse,
            "faults": drive.fault_counts(),
        }
        outcome = TrialOutcome(trial, start, goal, plan.nodes, driven, bool(drive.timed_out), mse, float(drive.seconds),
                               record["faults"])
        for sink in self.sinks:
            sink.trial(self.model, plan, driven, drive)
        return outcome, record, visit_rows


# ---------------------------------------------------------------------- run directories
# Creating, locking, cleaning up and validated reading of run folders: spikenav.runs.folder.


@dataclass
class TrainSummary:
    trials: int
    timeouts: int
    sim_hours: float
    wall_s: float
    mse_truth_first: float
    mse_truth_last: float
    model: str
    run: str
    #: Sensor faults injected and readings handled over the whole run, by name (zeros omitted).
    faults: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain dict of the fields."""
        return asdict(self)


def _start_world(config: TrainConfig):
    """The world and the agent's stream, both derived from the run's one seed."""
    from spikenav.worlds import make_world

    world_ss, agent_ss = np.random.SeedSequence(config.seed).spawn(2)
    world = make_world(config.world, seed=int(world_ss.generate_state(1)[0]), faults=SensorFaults.from_dict(config.faults),
                       **config.world_overrides)
    return world, np.random.default_rng(agent_ss)


def train(
    out: str | Path,
    config: TrainConfig | None = None,
    resume: bool = False,
    trials: int | None = None,
    seed: int | None = None,
    on_trial: Callable[[TrialOutcome, int], None] | None = None,
    stop_after: int | None = None,
    faults: SensorFaults | dict | str | None = None,
    record=None,
) -> TrainSummary:
    """Run (or resume) a training run in directory ``out``.

    Parameters
    ----------
    out : run directory.
    config : settings of a new run; on resume they are read from ``RUN/config.json``.
    resume : continue from the last checkpoint instead of refusing an existing run.
    trials, seed : override ``config`` (on resume: ``trials`` may change, ``seed`` must match).
    on_trial : called after each trial with (outcome, timeouts so far), e.g. a progress bar.
    stop_after : stop after this many trials in this call (simulates an interruption; tests).
    faults : sensor faults (a :class:`~spikenav.worlds.SensorFaults`, its dict, or a
        ``--faults`` string); overrides ``config.faults``; on resume it must match the run's.
    record : a :class:`spikenav.runs.recording.Recording` (``--bag``, ``--mcap``, ``--live``): the run
        is recorded from its first trial (a fresh run only).

    Returns
    -------
    TrainSummary

    Raises
    ------
    RunError
        If ``out`` already holds a run and ``resume`` is false, the settings conflict, or
        another process is training in ``out``.
    FaultConfigError
        A malformed ``faults``.
    """
    t_wall = time.perf_counter()
    if faults is not None and not isinstance(faults, SensorFaults):
        faults = SensorFaults.parse(faults) if isinstance(faults, str) else SensorFaults.from_dict(faults)
    # Refused settings (or an interruption) before the run's configuration exists remove exactly
    # the folders and files this call made, nothing else (spikenav.runs.folder).
    with open_run_folder(out) as (run, created):
        return _train_locked(run, config, resume, trials, seed, on_trial, stop_after, faults, t_wall, created, record)


def _train_locked(run, config, resume, trials, seed, on_trial, stop_after, faults, t_wall, created, recording=None) -> TrainSummary:
    cfg_path = run / "config.json"
    config = config or TrainConfig()
    if cfg_path.exists():
        if not resume:
            raise RunError(f"{run} already holds a run; pass --resume to continue it or choose another --out")
        saved, saved_cfg, calibration = read_run_config(run, TrainConfig, Calibration)
        if seed is not None and seed != saved_cfg.seed:
            raise RunError(f"{run} was started with seed {saved_cfg.seed}, not {seed}")
        if faults is not None and faults != SensorFaults.from_dict(saved_cfg.faults):
            raise RunError(f"{run} was started with sensor faults {saved_cfg.faults or 'none'}, not {faults.to_dict() or 'none'}")
        if trials is not None:
            saved_cfg.trials = trials
        config = saved_cfg
        if recording is not None:
            raise RunError("--bag, --mcap and --live record a run from its first trial; not with --resume")
    else:
        if seed is not None:
            config.seed = seed
        if trials is not None:
            config.trials = trials
        if faults is not None:
            config.faults = faults.to_dict()
        saved = calibration = None
    config.validate()
    world, agent_rng = _start_world(config)
    done = 0
    model = Model(world.graph, CostLayers(world.graph.n_edges, STANDARD_LAYERS),
                  meta={"source": "spikenav train", "world": config.world, "seed": config.seed,
                        "eprop_rule": config.eprop_rule})
    if saved is None:
        calibration = world.calibrate(n_drives=config.calibration_drives)
        if recording is not None:  # from the robot's placement on, every message is recorded
            recording.start(run, world, model, calibration)
        world.reset()
        truth = world.truth(calibration)
        if not (run / "truth.npz").exists():
            created.append(run / "truth.npz")
        _save_truth(run / "truth.npz", truth)
        # config.json last: until it exists the directory holds no run and a relaunch starts afresh.
        write_text_atomic(cfg_path, json.dumps({
            "format": "spikenav-run", "version": 1, "config": asdict(config),
            "calibration": {k: v.to_dict() for k, v in calibration.items()},
        }, indent=1, sort_keys=True))
    if not (run / "trials.sqlite").exists():
        created.append(run / "trials.sqlite")
    store = TrialStore(run / "trials.sqlite")
    try:
        if saved is not None:
            store.check()  # a corrupt row fails the resume now, before any trial runs
            truth = load_truth(run, world.graph.n_edges)
            # The newest checkpoint the store covers: trials after it re-run identically.
            ck = latest_checkpoint(run, at_most=store.last_trial())
            if ck is None:  # killed before the first checkpoint: the world as at the start
                world.calibrate(n_drives=config.calibration_drives)
                world.reset()
            else:
                done, path = ck
                model = restore_checkpoint(path, agent_rng, world)
                if model.graph.n_edges != world.graph.n_edges:
                    raise RunError(f"checkpoint {path} holds a map of {model.graph.n_edges} edges, the world has "
                                   f"{world.graph.n_edges}")
        if done > config.trials:
            raise RunError(f"{run} already holds {done} trials; ask for at least that many (--trials {done})")
        agent = Agent(world, model, calibration, agent_rng, config, truth, sinks=recording.sinks() if recording else None)
        # Only now that the resume is known to work is the store changed.
        store.truncate_after(done)
        if store.get_meta("config") != asdict(config):
            store.set_meta("config", asdict(config))
        target = config.trials if stop_after is None else min(config.trials, done + stop_after)
        for trial in range(done + 1, target + 1):
            outcome, record, visits = agent.run_trial(trial)
            store.add_trial(trial, record, visits)  # the record first, then the state (see module notes)
            ck_model = Model(model.graph, model.layers, meta={**model.meta, "trials": trial, "checkpoint": {
                "trial": trial, "agent_rng": agent_rng.bit_generator.state, "world": world.state_dict()}})
            ck_model.save(_checkpoint_path(run, trial))
            if on_trial:
                on_trial(outcome, _count_timeouts(store))
        summary = store.summary()
    finally:
        store.close()
    final = None
    if target == config.trials:
        model.meta["trials"] = config.trials
        final = model.save(run / "model.npz")
    if recording is not None:
        recording.finish(world)
    return TrainSummary(**summary, wall_s=time.perf_counter() - t_wall, model=str(final) if final else "", run=str(run))


def _count_timeouts(store: TrialStore) -> int:
    return int(store.db.execute("SELECT COALESCE(SUM(timed_out), 0) FROM trials").fetchone()[0])
