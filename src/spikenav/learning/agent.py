"""A training run: the agent's trials (:mod:`spikenav.learning.trial`) in a run directory, resumable.

A training run lives in a directory::

    RUN/config.json              settings, calibration (JSON)
    RUN/truth.npz                the world's expected cost per edge and layer (for scoring)
    RUN/checkpoints/trial_NNNN.npz   model after trial N; its metadata holds the RNG and
                                 world state, so a run resumes bit for bit
    RUN/model.npz                the final model (``spikenav.load``)
    RUN/trials.sqlite            one row per trial and per waypoint entered
    RUN/.lock                    held (``flock``) while a process trains in RUN

One seed drives everything: it is split (``numpy.random.SeedSequence``) into the world's
stream and the agent's (goal selection) stream (:func:`start_world`). The same seed gives the
same run, and a run resumed from any checkpoint ends with the same bytes in ``model.npz``.

Learning is the one step of :mod:`spikenav.learning.step`, with the rule ``eprop_rule``
(:data:`spikenav.learning.rules.RULES`; default ``"driven"``, the rule of the authors' 350
training trials: only the driven edges move, each leg with its source waypoint's trace, and
the blocked layer only on a timeout, toward 10). With the waypoint rules (``"text"``,
``"incoming"``) a waypoint entered also measures ``blocked = 1`` and a timeout moves the
blocked delays into the waypoint not reached (docs/modelling.md "E-prop: the three readings").
``eprop_legs = "previous"`` makes each waypoint learn the leg before's costs. Goals are drawn
by ``exploration`` (:data:`spikenav.learning.explore.EXPLORATIONS`; default the released per-coordinate
flight). The settings and their deprecated names: :mod:`spikenav.learning.trainconfig`.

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

The agent, its settings and the run folder's helpers are importable from here as before.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spikenav.core.layers import STANDARD_LAYERS, Calibration, CostLayers
from spikenav.learning.trainconfig import EPROP_LEGS, TRACE_RULES, TrainConfig, settle_config
from spikenav.learning.trial import Agent, TrainingWorld, TrialOutcome, Truth, mse_against_truth
from spikenav.model import Model
from spikenav.runs.folder import (
    RunError,
    checkpoint_path,
    latest_checkpoint,
    load_truth,
    open_run_folder,
    read_run_config,
    restore_checkpoint,
    run_lock,
    save_truth,
    write_run_config,
)
from spikenav.runs.recording import Recording
from spikenav.runs.trialstore import TrialStore
from spikenav.worlds import make_world
from spikenav.worlds.park.faults import SensorFaults

__all__ = [
    "EPROP_LEGS",
    "TRACE_RULES",
    "Agent",
    "RunError",
    "TrainConfig",
    "TrainSummary",
    "TrialOutcome",
    "count_timeouts",
    "latest_checkpoint",
    "load_truth",
    "mse_against_truth",
    "open_run_folder",
    "read_run_config",
    "restore_checkpoint",
    "run_lock",
    "save_checkpoint",
    "start_world",
    "train",
]


@dataclass
class TrainSummary:
    """What a training run did (:func:`train`'s answer; ``spikenav train --json``).

    Examples
    --------
    >>> from spikenav.learning.agent import TrainSummary
    >>> s = TrainSummary(3, 1, 0.1, 2.0, 4.0, 3.0, "RUN/model.npz", "RUN")
    >>> s.to_dict()["timeouts"]
    1
    """

    # Written out, not shared: a record's own fields (LegReading's and LearnSummary's look alike).
    trials: int
    timeouts: int
    sim_hours: float
    wall_s: float
    mse_truth_first: float
    mse_truth_last: float
    model: str
    run: str
    #: Sensor faults injected and readings handled over the whole run, by name (zeros omitted).
    faults: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return asdict(self)


def start_world(config: TrainConfig) -> tuple[TrainingWorld, np.random.Generator]:
    """The world and the agent's stream, both derived from the run's one seed.

    Parameters
    ----------
    config : TrainConfig
        ``world``, ``seed``, ``faults`` and ``world_overrides`` are read.

    Returns
    -------
    world : TrainingWorld
        The world ``config.world`` built with the first of the seed's two streams.
    rng : numpy.random.Generator
        The agent's stream (goal selection), the second.

    Examples
    --------
    >>> from spikenav.learning.agent import TrainConfig, start_world
    >>> world, rng = start_world(TrainConfig(seed=7))
    >>> world.graph.n_nodes > 0, type(rng).__name__
    (True, 'Generator')
    """
    world_ss, agent_ss = np.random.SeedSequence(config.seed).spawn(2)
    world = make_world(
        config.world,
        seed=int(world_ss.generate_state(1)[0]),
        faults=SensorFaults.from_dict(config.faults),
        **config.world_overrides,
    )
    return world, np.random.default_rng(agent_ss)


def count_timeouts(store: TrialStore) -> int:
    """Trials of ``store`` that ended in a timeout.

    Examples
    --------
    >>> from spikenav.learning.agent import count_timeouts
    >>> import tempfile, pathlib
    >>> from spikenav.runs.trialstore import TrialStore
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with TrialStore(pathlib.Path(d) / "trials.sqlite") as store:
    ...         count_timeouts(store)
    0
    """
    return int(store.db.execute("SELECT COALESCE(SUM(timed_out), 0) FROM trials").fetchone()[0])


def train(
    out: str | Path,
    config: TrainConfig | None = None,
    resume: bool = False,
    trials: int | None = None,
    seed: int | None = None,
    on_trial: Callable[[TrialOutcome, int], None] | None = None,
    stop_after: int | None = None,
    faults: SensorFaults | dict[str, Any] | str | None = None,
    record: Recording | None = None,
) -> TrainSummary:
    """Run (or resume) a training run in directory ``out``.

    Parameters
    ----------
    out : str or Path
        The run directory.
    config : TrainConfig, optional
        Settings of a new run; on resume they are read from ``RUN/config.json``.
    resume : bool
        Continue from the last checkpoint instead of refusing an existing run.
    trials, seed : int, optional
        Override ``config`` (on resume: ``trials`` may change, ``seed`` must match).
    on_trial : callable, optional
        Called after each trial with (outcome, timeouts so far), e.g. a progress bar.
    stop_after : int, optional
        Stop after this many trials in this call (simulates an interruption; tests).
    faults : SensorFaults, dict or str, optional
        Sensor faults (a :class:`~spikenav.worlds.SensorFaults`, its dict, or a ``--faults``
        string); overrides ``config.faults``; on resume it must match the run's.
    record : Recording, optional
        A :class:`spikenav.runs.recording.Recording` (``--bag``, ``--mcap``, ``--live``): the run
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

    Examples
    --------
    Not run here: calibration drives take a minute.

    >>> import tempfile, pathlib
    >>> from spikenav.learning.agent import TrainConfig, train
    >>> with tempfile.TemporaryDirectory() as d:  # doctest: +SKIP
    ...     summary = train(pathlib.Path(d) / "run", TrainConfig(trials=2, calibration_drives=4))
    """
    t_wall = time.perf_counter()
    if faults is not None and not isinstance(faults, SensorFaults):
        faults = SensorFaults.parse(faults) if isinstance(faults, str) else SensorFaults.from_dict(faults)
    # Refused settings (or an interruption) before the run's configuration exists remove exactly
    # the folders and files this call made, nothing else (spikenav.runs.folder).
    with open_run_folder(out) as (run, created):
        return _train_locked(run, config, resume, trials, seed, on_trial, stop_after, faults, t_wall, created, record)


def _begin_run(
    run: Path, world: Any, model: Model, config: TrainConfig, created: list[Path], recording: Recording | None
) -> tuple[dict[str, Calibration], Truth]:
    """A fresh run: calibrate, place the robot, save the truth, then ``config.json`` (the run exists)."""
    calibration: dict[str, Calibration] = world.calibrate(n_drives=config.calibration_drives)
    if recording is not None:  # from the robot's placement on, every message is recorded
        recording.start(run, world, model, calibration)
    world.reset()
    truth: Truth = world.truth(calibration)
    if not (run / "truth.npz").exists():
        created.append(run / "truth.npz")
    save_truth(run / "truth.npz", truth)
    # config.json last: until it exists the directory holds no run and a relaunch starts afresh.
    write_run_config(run, config, calibration)
    return calibration, truth


def _resume_run(
    run: Path, store: TrialStore, world: Any, model: Model, config: TrainConfig, agent_rng: np.random.Generator
) -> tuple[int, Model, Truth]:
    """A saved run: the trials done, the model and world as after the last, and the truth."""
    store.check()  # a corrupt row fails the resume now, before any trial runs
    truth = load_truth(run, world.graph.n_edges)
    # The newest checkpoint the store covers: trials after it re-run identically.
    ck = latest_checkpoint(run, at_most=store.last_trial())
    if ck is None:  # killed before the first checkpoint: the world as at the start
        world.calibrate(n_drives=config.calibration_drives)
        world.reset()
        return 0, model, truth
    done, path = ck
    model = restore_checkpoint(path, agent_rng, world)
    if model.graph.n_edges != world.graph.n_edges:
        raise RunError(
            f"checkpoint {path} holds a map of {model.graph.n_edges} edges, the world has {world.graph.n_edges}"
        )
    return done, model, truth


def save_checkpoint(run: Path, model: Model, trial: int, agent_rng: np.random.Generator, world: Any) -> None:
    """Save ``RUN/checkpoints/trial_NNNN.npz``: the model after ``trial``, the agent's RNG and the world's state.

    A resume starts there (:func:`spikenav.runs.folder.restore_checkpoint`).

    Examples
    --------
    >>> from spikenav.learning.agent import save_checkpoint
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from spikenav import Model, WaypointGraph
    >>> from spikenav.runs.folder import latest_checkpoint
    >>> class Still:
    ...     def state_dict(self):
    ...         return {}
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_checkpoint(pathlib.Path(d), Model(WaypointGraph.grid(2, 2)), 3, np.random.default_rng(0), Still())
    ...     latest_checkpoint(pathlib.Path(d))[0]
    3
    """
    ck_model = Model(
        model.graph,
        model.layers,
        meta={
            **model.meta,
            "trials": trial,
            "checkpoint": {"trial": trial, "agent_rng": agent_rng.bit_generator.state, "world": world.state_dict()},
        },
    )
    ck_model.save(checkpoint_path(run, trial))


def _train_locked(
    run: Path,
    config: TrainConfig | None,
    resume: bool,
    trials: int | None,
    seed: int | None,
    on_trial: Callable[[TrialOutcome, int], None] | None,
    stop_after: int | None,
    faults: SensorFaults | None,
    t_wall: float,
    created: list[Path],
    recording: Recording | None = None,
) -> TrainSummary:
    config, calibration = settle_config(run, config, resume, trials, seed, faults, recording)
    resumed = calibration is not None
    world: Any
    world, agent_rng = start_world(config)
    done = 0
    model = Model(
        world.graph,
        CostLayers(world.graph.n_edges, STANDARD_LAYERS),
        meta={"source": "spikenav train", "world": config.world, "seed": config.seed, "eprop_rule": config.eprop_rule},
    )
    if calibration is None:
        calibration, truth = _begin_run(run, world, model, config, created, recording)
    if not (run / "trials.sqlite").exists():
        created.append(run / "trials.sqlite")
    store = TrialStore(run / "trials.sqlite")
    try:
        if resumed:
            done, model, truth = _resume_run(run, store, world, model, config, agent_rng)
        if done > config.trials:
            raise RunError(f"{run} already holds {done} trials; ask for at least that many (--trials {done})")
        agent = Agent(
            world, model, calibration, agent_rng, config, truth, sinks=recording.sinks() if recording else None
        )
        # Only now that the resume is known to work is the store changed.
        store.truncate_after(done)
        if store.get_meta("config") != asdict(config):
            store.set_meta("config", asdict(config))
        target = config.trials if stop_after is None else min(config.trials, done + stop_after)
        for trial in range(done + 1, target + 1):
            outcome, record, visits = agent.run_trial(trial)
            store.add_trial(trial, record, visits)  # the record first, then the state (see module notes)
            save_checkpoint(run, model, trial, agent_rng, world)
            if on_trial:
                on_trial(outcome, count_timeouts(store))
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
