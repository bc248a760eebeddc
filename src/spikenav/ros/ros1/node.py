"""``spikenav ros run``: the paper's loop on a ROS robot, in a run directory like ``train``'s.

Each trial is :meth:`spikenav.learning.agent.Agent.run_trial` (Levy goal, SWP plan, drive, measure,
E-prop) with a :class:`RosWorld` in place of the simulator: its ``drive`` sends the robot
waypoint to waypoint over ROS (``cmd_vel`` from the shared waypoint controller, or goals
for move_base) and measures each leg with the shared measurement pipeline
(:mod:`spikenav.ros.ros1.legs`).

The run directory is that of ``spikenav train`` (``config.json`` with the calibration,
``trials.sqlite``, ``checkpoints/trial_NNNN.npz``, ``model.npz``) and is written the same
crash-safe way: the trial's store row first, its checkpoint second, both atomic. After a
crash or a restart (``--resume``, also fine for a run that does not exist yet) the run goes
on from the newest checkpoint the store covers; an interrupted trial is driven again from
where the robot now is, so no completed trial is lost. The goal sequence's generator is in
every checkpoint. There is no world state to restore: the robot is where it is.

Calibration (no drives at all when it is known):

* ``--calibration RUN/config.json`` (or a run folder): the sensor -> cost bands of an earlier run;
* ``--calibration release``, and the default on the paper's robot (the authors' Jackal topic
  map, no ``--topics``): the released code's fixed bands (:data:`spikenav.worlds.park.calibration.RELEASE_BANDS`);
* otherwise (another robot, or ``--calibration-drives N`` asked for): the robot first makes
  ``--calibration-drives`` random drives of 3 to 5 waypoints from where it stands
  (:data:`SHORT_CALIBRATION_DRIVES` by default, not the simulator's 40) and the bands are
  fitted as the simulator fits them.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from spikenav._util.atomic import remove_stale_temps
from spikenav.core.layers import Calibration
from spikenav.learning.agent import Agent, TrainConfig, TrainSummary, count_timeouts, save_checkpoint
from spikenav.model import Model, import_legacy, load
from spikenav.robot.params import RobotConfig
from spikenav.ros.ros1.link import RosLink
from spikenav.ros.ros1.topics import RobotTopics, load_topics
from spikenav.runs.folder import RunError, latest_checkpoint, run_lock, write_run_config
from spikenav.runs.trialstore import TrialStore
from spikenav.worlds.park.calibration import release_calibration

#: Sensors that must have published before the robot is placed; the fix (or an initialpose),
#: the driver feedback and the odometry must follow within ``--wait`` once it drives.
REQUIRED_SENSORS = ("imu", "scan")
#: Calibration drives on a robot other than the paper's when none are asked for.
SHORT_CALIBRATION_DRIVES = 8


@dataclass
class NodeOptions:
    """Settings of ``spikenav ros run`` (see its ``--help``).

    Examples
    --------
    >>> from spikenav.ros.ros1 import NodeOptions, load_topics
    >>> opts = NodeOptions(model="park.npz", out="run", topics=load_topics(None), trials=3, seed=1)
    >>> opts.drive, opts.wait_s
    ('cmd_vel', 15.0)
    """

    model: str
    out: str
    topics: RobotTopics
    trials: int | None = None
    seed: int | None = None
    resume: bool = False
    drive: str = "cmd_vel"
    calibration: str | None = None
    calibration_drives: int | None = None
    wait_s: float = 15.0
    settle_s: float | None = None  # None: the link's own (SETTLE_S)
    record_inputs: str | None = None
    mcap: str | None = None
    live: bool = False
    keep: bool = False
    port: int = 8765
    topics_file: str | None = None
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_args(cls, args) -> NodeOptions:
        """The options of `spikenav ros run` from its parsed arguments."""
        return cls(
            **run_options_of(args),
            topics=load_topics(args.topics),
            drive=args.drive,
            record_inputs=args.record_inputs,
            live=args.live,
            keep=args.keep,
            port=args.port,
        )


def run_options_of(args) -> dict:
    """The :class:`NodeOptions` fields ``spikenav ros run`` and ``spikenav ros2 run`` both take, from their arguments.

    Parameters
    ----------
    args : argparse.Namespace
        With ``model``, ``out``, ``topics``, ``trials``, ``seed``, ``resume``, ``calibration``,
        ``calibration_drives``, ``wait``, ``settle`` and ``mcap``.

    Returns
    -------
    dict
        Keyword arguments of :class:`NodeOptions` (not ``topics`` and ``drive``: each ROS reads its own).
    """
    return {
        "model": args.model,
        "out": args.out,
        "trials": args.trials,
        "seed": args.seed,
        "resume": args.resume,
        "calibration": args.calibration,
        "calibration_drives": args.calibration_drives,
        "wait_s": args.wait,
        "settle_s": args.settle,
        "mcap": args.mcap,
        "topics_file": args.topics,
    }


def chosen_calibration(opts: NodeOptions) -> tuple[dict[str, Calibration] | None, str]:
    """The calibration known before driving (None: calibrate by driving) and where it came from."""
    if opts.calibration == "release" or (
        opts.calibration is None and opts.topics_file is None and opts.calibration_drives is None
    ):
        return release_calibration(), "release bands"
    if opts.calibration:
        return read_calibration(opts.calibration), str(opts.calibration)
    return None, "calibration drives"


def read_calibration(path: str | Path) -> dict[str, Calibration]:
    """The calibration of a training run's ``config.json`` (or of the run directory holding it).

    Raises
    ------
    RunError
        Not a readable run configuration.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "config.json"
    try:
        saved = json.loads(p.read_text())
        return {k: Calibration(**saved["calibration"][k]) for k in ("current", "obstacle", "slope")}
    except FileNotFoundError:
        raise RunError(f"calibration file {p} does not exist") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise RunError(f"{p} holds no usable calibration ({exc})") from None


def _notice(line: str) -> None:
    print(f"spikenav ros run: {line}", file=sys.stderr, flush=True)


def load_start_model(path) -> Model:
    """The map ``--model`` names: a model file, a run folder (its ``model.npz``), or an authors'
    network pickle (``.pkl``, read with the restricted loader, as ``spikenav import-legacy``).

    Raises
    ------
    ModelFileError, LegacyFormatError
    """
    p = Path(path)
    if p.is_dir():
        p = p / "model.npz"
    if p.suffix.lower() == ".pkl":
        return import_legacy(p)
    return load(p)


def run_ros_node(opts: NodeOptions, on_trial=None, link=None, on_summary=None) -> TrainSummary:
    """Run (or resume) ``spikenav ros run``; see the module notes. ``link``: another transport
    with :class:`~spikenav.ros.ros1.link.RosLink`'s methods (ROS 2: :mod:`spikenav.ros.ros2.link`);
    one whose ``needs_origin`` is false places the robot in the map frame without GPS. With
    ``opts.keep`` and a live server, ``on_summary(summary)`` is called when training is done and
    the server stays up until interrupted (SIGINT).

    Parameters
    ----------
    opts : NodeOptions
    on_trial : callable, optional
        Called after each trial with its outcome and the run's timeouts so far.
    link, on_summary : optional
        As above (the default link: ROS 1 through rospy).

    Returns
    -------
    TrainSummary

    Raises
    ------
    RunError, ModelFileError, TopicConfigError, MasterUnreachableError, TopicError

    Examples
    --------
    Three trials against a robot (or ``spikenav ros sim``) on the ROS master of ``ROS_MASTER_URI``
    (skipped here: it needs the master and a robot publishing):

    >>> from spikenav.ros.ros1 import NodeOptions, load_topics, run_ros_node
    >>> opts = NodeOptions(model="park.npz", out="run", topics=load_topics(None), trials=3)
    >>> summary = run_ros_node(opts)  # doctest: +SKIP
    """
    if link is None:
        link = RosLink(opts.topics, opts.wait_s, _notice, listen_cmd=opts.drive == "move_base")
    if opts.settle_s is not None:
        link.settle_s = opts.settle_s
    t_wall = time.perf_counter()
    start_model, run, calibration = _checked_start(opts, link)
    robot_config = opts.topics.robot_config()  # a bad [robot] table fails before anything is written
    created = not run.exists()
    run.mkdir(parents=True, exist_ok=True)
    try:
        with run_lock(run):
            remove_stale_temps(run)
            remove_stale_temps(run / "checkpoints")
            if opts.mcap and Path(opts.mcap).exists():
                raise RunError(f"{opts.mcap} exists; choose another MCAP file")
            link.start()
            try:
                return _drive_run(
                    run, opts, link, (start_model, robot_config, calibration), on_trial, t_wall, on_summary
                )
            finally:
                link.close()
    except BaseException:
        if created and not (run / "config.json").exists():
            shutil.rmtree(run, ignore_errors=True)
        raise


def _drive_run(
    run: Path,
    opts: NodeOptions,
    link,
    start: tuple[Model, RobotConfig, dict[str, Calibration] | None],
    on_trial,
    t_wall: float,
    on_summary,
) -> TrainSummary:
    """With the link started: the recorder, the world and the Foxglove log around the trials
    (``start``: the start model, the robot's settings, the calibration when known).
    """
    from spikenav.ros.ros1.legs import RosWorld

    start_model, robot_config, calibration = start

    recorder = flog = sink = None
    try:
        link.wait_for_sensors(REQUIRED_SENSORS)
        if opts.record_inputs:
            from spikenav.ros.ros1.record import InputRecorder
            from spikenav.ros.ros1.rospy_lib import rospy

            recorder = InputRecorder(opts.record_inputs, opts.topics, start_model.graph, rospy().resolve_name)
        world = RosWorld(start_model.graph, link, robot_config, drive=opts.drive, on_event=_notice, recorder=recorder)
        if opts.mcap or opts.live:
            from spikenav.ros.ros1.foxglove import open_foxglove

            flog, sink = open_foxglove(opts, start_model.graph, world, _notice)
        summary = _run_locked(run, opts, start_model, world, calibration, on_trial, t_wall, sink)
        if opts.keep and flog is not None and flog.port:
            from spikenav.ros.ros1.foxglove import keep_serving

            keep_serving(flog.port, summary, on_summary, _notice)
        if flog is not None:
            flog.close()
            flog = None
        return summary
    finally:
        if flog is not None:
            flog.abort()
        if recorder is not None:
            recorder.close()


def _checked_start(opts: NodeOptions, link) -> tuple[Model, Path, dict[str, Calibration] | None]:
    """The start model, the run folder and the calibration, each checked before anything is written."""
    start_model = load_start_model(opts.model)
    if start_model.graph.origin is None and opts.topics.origin is None and getattr(link, "needs_origin", True):
        raise RunError(
            f"{opts.model} has no geographic origin, so GPS fixes cannot be placed on its waypoints "
            "(give [frame] origin in the --topics file)"
        )
    run = Path(opts.out)
    if (run / "config.json").exists() and not opts.resume:
        raise RunError(f"{run} already holds a run; pass --resume to continue it or choose another --out")
    calibration, calibration_source = chosen_calibration(opts)
    opts.extra["calibration_source"] = calibration_source
    return start_model, run, calibration


def _run_locked(
    run: Path, opts: NodeOptions, start_model: Model, world, calibration, on_trial, t_wall, sink=None
) -> TrainSummary:
    cfg_path = run / "config.json"
    if cfg_path.exists():
        config, calibration = _saved_config(run, opts)
    else:
        config, calibration = _new_config(run, opts, world, calibration)
    config.validate()
    # The goal stream is split from the seed exactly as in `spikenav train`.
    _world_ss, agent_ss = np.random.SeedSequence(config.seed).spawn(2)
    agent_rng = np.random.default_rng(agent_ss)
    model = Model(
        start_model.graph,
        start_model.layers.copy(),
        meta={**start_model.meta, "source": "spikenav ros run", "seed": config.seed},
    )
    store = TrialStore(run / "trials.sqlite")
    try:
        model = _train(run, config, model, agent_rng, world, calibration, store, on_trial, sink)
        summary = store.summary()
    finally:
        store.close()
    model.meta["trials"] = config.trials
    final = model.save(run / "model.npz")
    return TrainSummary(**summary, wall_s=time.perf_counter() - t_wall, model=str(final), run=str(run))


def _saved_config(run: Path, opts: NodeOptions) -> tuple[TrainConfig, dict[str, Calibration]]:
    """The configuration and calibration of a run being resumed (``--trials`` may raise its count)."""
    cfg_path = run / "config.json"
    try:
        saved = json.loads(cfg_path.read_text())
        config = TrainConfig(**saved["config"])
        calibration = {k: Calibration(**v) for k, v in saved["calibration"].items()}
    except (ValueError, KeyError, TypeError) as exc:
        raise RunError(f"{cfg_path} is not a readable run configuration ({exc})") from None
    if opts.seed is not None and opts.seed != config.seed:
        raise RunError(f"{run} was started with seed {config.seed}, not {opts.seed}")
    if opts.trials is not None:
        config.trials = opts.trials
    return config, calibration


def _new_config(
    run: Path, opts: NodeOptions, world, calibration: dict[str, Calibration] | None
) -> tuple[TrainConfig, dict[str, Calibration]]:
    """A new run's configuration, its calibration (driven for when not known) and its ``config.json``."""
    config = TrainConfig(world="ros")
    if opts.seed is not None:
        config.seed = opts.seed
    if opts.trials is not None:
        config.trials = opts.trials
    if calibration is None:
        config.calibration_drives = opts.calibration_drives or SHORT_CALIBRATION_DRIVES
    config.validate()
    if calibration is None:
        calibration = world.calibrate(config.calibration_drives, np.random.default_rng([config.seed, 0xCA1]))
    write_run_config(
        run,
        config,
        calibration,
        ros={
            "model": str(opts.model),
            "topics": opts.topics.to_dict(),
            "drive": opts.drive,
            "calibration": opts.extra.get("calibration_source"),
        },
    )
    return config, calibration


def _train(run: Path, config: TrainConfig, model: Model, agent_rng, world, calibration, store, on_trial, sink) -> Model:
    """The trials from the newest checkpoint the store covers on, each stored and checkpointed; the model."""
    done = 0
    ck = latest_checkpoint(run, at_most=store.last_trial())
    if ck is not None:
        done, path = ck
        model = load(path)
        state = model.meta.pop("checkpoint")
        agent_rng.bit_generator.state = state["agent_rng"]
    if done > config.trials:
        raise RunError(f"{run} already holds {done} trials; ask for at least that many (--trials {done})")
    store.truncate_after(done)
    store.set_meta("config", asdict(config))
    world.publish_map(model)
    if sink is not None:
        sink.start(model)
    agent = Agent(world, model, calibration, agent_rng, config, truth=None, sinks=[sink] if sink else None)
    for trial in range(done + 1, config.trials + 1):
        world.begin_trial(trial)
        outcome, record, visits = agent.run_trial(trial)
        store.add_trial(trial, record, visits)
        save_checkpoint(run, model, trial, agent_rng, world)
        world.publish_map(model)
        if on_trial:
            on_trial(outcome, count_timeouts(store))
    return model
