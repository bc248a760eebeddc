"""Which bag topic is which: the topic mapping (defaults, or a TOML file for bags recorded elsewhere).

A TOML mapping may have these tables, each optional; any other table or key is refused::

    [topics]                        # bag topic names; "" ignores a stream
    imu = "/gx5/imu/data"           # sensor_msgs/Imu (orientation)
    scan = "scan"                   # sensor_msgs/LaserScan
    fix = "/fone_gps/fix"           # sensor_msgs/NavSatFix (converted with [frame] origin)
    fix_local = "odometry/gps"      # nav_msgs/Odometry: fixes in the local frame (used when present)
    feedback = "feedback"           # jackal_msgs/Feedback (driver currents)
    odometry = "odometry/filtered"  # nav_msgs/Odometry (twist.linear.x: wheel speed)
    cmd_vel = "cmd_vel"             # geometry_msgs/Twist (the control ticks)
    initialpose = "initialpose"     # geometry_msgs/PoseWithCovarianceStamped (estimate resets)
    plan = "plan"                   # nav_msgs/Path (intent)
    goal = "move_base_simple/goal"  # geometry_msgs/PoseStamped (intent, when there is no plan)
    calibration = "/spikenav/calibration"  # std_msgs/String (JSON calibration, written by train --bag)

    [imu]
    upside_down = false             # the paper's Jackal had its IMU upside down (true)

    [frame]
    origin = [33.646362, -117.843127]   # (lat, lon) of the local frame; default: the model's

    [robot]                         # RobotConfig fields (reach_m, timeout_s, window_lo, ...)
    timeout_s = 45.0
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from spikenav._util.outpath import regular_input
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_SPEC_BYTES, NumberError, bounded_float
from spikenav.robot.params import RobotConfig, RobotConfigError


class BagError(SpikenavError, ValueError):
    """A bag or its topic mapping cannot be used (unreadable, missing or mistyped topic, bad mapping)."""


@dataclass(frozen=True)
class Topics:
    """Bag topic names of each stream (empty: not used).

    Examples
    --------
    >>> from spikenav.formats.bags import Topics
    >>> Topics(fix="/gps/fix").fix, Topics().imu
    ('/gps/fix', '/gx5/imu/data')
    """

    imu: str = "/gx5/imu/data"
    scan: str = "scan"
    fix: str = "/fone_gps/fix"
    fix_local: str = "odometry/gps"
    feedback: str = "feedback"
    odometry: str = "odometry/filtered"
    cmd_vel: str = "cmd_vel"
    initialpose: str = "initialpose"
    plan: str = "plan"
    goal: str = "move_base_simple/goal"
    calibration: str = "/spikenav/calibration"


@dataclass(frozen=True)
class TopicMap:
    """A topic mapping: names, the IMU mounting, the local frame's origin and robot settings."""

    topics: Topics = field(default_factory=Topics)
    imu_upside_down: bool = False
    origin: tuple[float, float] | None = None
    robot: dict = field(default_factory=dict)
    #: Topics named explicitly (a TOML file): missing ones are an error, not a warning.
    explicit: frozenset = frozenset()

    def robot_config(self, base: RobotConfig) -> RobotConfig:
        """``base`` with this mapping's ``[robot]`` settings applied."""
        if not self.robot:
            return base
        try:
            return RobotConfig.from_dict({**base.to_dict(), **self.robot})
        except RobotConfigError as exc:
            raise BagError(f"topic mapping [robot]: {exc}") from None


_TABLES = {"topics", "imu", "frame", "robot"}


def load_topic_map(path: str | Path | None) -> TopicMap:
    r"""Read a TOML topic mapping (None: the defaults, which :mod:`spikenav.formats.bags.write` writes).

    Raises
    ------
    BagError
        Unreadable TOML, an unknown table or key, a value of the wrong type.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.formats.bags import load_topic_map
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "topics.toml"
    >>> _ = path.write_text('[topics]\nfix = "/gps/fix"\n')
    >>> load_topic_map(path).topics.fix, load_topic_map(None).topics.fix
    ('/gps/fix', '/fone_gps/fix')
    """
    if path is None:
        return TopicMap()
    data = _read_toml(path)
    t = _checked_topics(path, data.get("topics", {}))
    imu = data.get("imu", {})
    if set(imu) - {"upside_down"}:
        raise BagError(
            f"topic mapping {path}: unknown key(s) in [imu]: {', '.join(sorted(set(imu) - {'upside_down'}))}"
        )
    if not isinstance(imu.get("upside_down", False), bool):
        raise BagError(f"topic mapping {path}: imu.upside_down must be true or false")
    frame = data.get("frame", {})
    if set(frame) - {"origin"}:
        raise BagError(f"topic mapping {path}: unknown key(s) in [frame]: {', '.join(sorted(set(frame) - {'origin'}))}")
    robot = data.get("robot", {})
    _check_robot(path, robot)
    return TopicMap(
        topics=replace(Topics(), **t),
        imu_upside_down=bool(imu.get("upside_down", False)),
        origin=_checked_origin(path, frame.get("origin")),
        robot=dict(robot),
        explicit=frozenset(t),
    )


def _read_toml(path: str | Path) -> dict:
    """The mapping's TOML, its tables checked to be the known ones."""
    import tomllib

    try:
        regular_input(path, "topic mapping", MAX_SPEC_BYTES, BagError)  # stat first: a FIFO is never opened
        data = tomllib.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise BagError(
            f"cannot read topic mapping {path}: {exc.strerror if hasattr(exc, 'strerror') and exc.strerror else exc}"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise BagError(f"topic mapping {path} is not valid TOML: {exc}") from None
    unknown = set(data) - _TABLES
    if unknown:
        raise BagError(
            f"topic mapping {path}: unknown table(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(_TABLES))}"
        )
    for name in _TABLES & set(data):
        if not isinstance(data[name], dict):
            raise BagError(f"topic mapping {path}: {name} must be a table")
    return data


def _checked_topics(path: str | Path, t: dict) -> dict:
    """The ``[topics]`` table: known keys, string values."""
    names = {f.name for f in fields(Topics)}
    bad = set(t) - names
    if bad:
        raise BagError(
            f"topic mapping {path}: unknown topic key(s) {', '.join(sorted(bad))}; known: {', '.join(sorted(names))}"
        )
    for k, v in t.items():
        if not isinstance(v, str):
            raise BagError(f'topic mapping {path}: topics.{k} must be a string (a topic name, or "" for none)')
    return t


def _checked_origin(path: str | Path, origin) -> tuple[float, float] | None:
    """``frame.origin`` as (lat, lon), None when not given."""
    if origin is None:
        return None
    try:  # bounded (spikenav.core.limits): a 400-digit latitude is refused, not an OverflowError
        if not isinstance(origin, list) or len(origin) != 2:
            raise NumberError("not two numbers")
        return (bounded_float(origin[0], "lat", -90, 90), bounded_float(origin[1], "lon", -180, 180))
    except NumberError:
        raise BagError(f"topic mapping {path}: frame.origin must be [lat, lon] in degrees") from None


def _check_robot(path: str | Path, robot: dict) -> None:
    """The ``[robot]`` table: bounded numbers that make a valid RobotConfig."""
    for k, v in robot.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            try:
                bounded_float(v, f"robot.{k}")
            except NumberError as exc:
                raise BagError(f"topic mapping {path} [robot]: {exc}") from None
    try:
        RobotConfig.from_dict({**RobotConfig().to_dict(), **robot})
    except (RobotConfigError, TypeError) as exc:
        raise BagError(f"topic mapping {path} [robot]: {exc}") from None
