"""Which topics the node and the simulator use: names (and types) from a TOML file.

The file has the format of ``learn-bag``'s topic mapping (:mod:`spikenav.formats.bags.topics`), so one
file serves a robot live and its recordings; each table is optional::

    # jackal.toml
    [topics]
    fix = "/gps/fix"                                                   # a name ...
    scan = { name = "/front/scan", type = "sensor_msgs/LaserScan" }   # ... or name and type
    [imu]
    upside_down = true        # the authors' IMU was mounted upside down
    [frame]
    origin = [33.646362, -117.843127]   # (lat, lon) of the map's local frame; default the model's
    [robot]                   # spikenav.robot.RobotConfig fields; default the simulated park's robot
    timeout_s = 45.0

Defaults are the authors' Jackal (``shared/formats/ros.md``). Each role has one message type
(the node decodes exactly that); a ``type`` given for a role must be it. ``fix_local`` and
``calibration`` (bag-only streams) are accepted and not used live. Unknown tables, roles or
keys are refused with one line naming them, so a misspelt topic never silently falls back to
a default.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from spikenav.core.errors import SpikenavError
from spikenav.robot.params import RobotConfig


class TopicConfigError(SpikenavError, ValueError):
    """A topic map file that cannot be used (unreadable, unknown keys, wrong types)."""


#: role -> (default name, message type, what for)
ROLES: dict[str, tuple[str, str, str]] = {
    "scan": ("scan", "sensor_msgs/LaserScan", "obstacles and blocking"),
    "feedback": ("feedback", "jackal_msgs/Feedback", "current drawn"),
    "imu": ("/gx5/imu/data", "sensor_msgs/Imu", "slope (roll, pitch) and heading"),
    "fix": ("/fone_gps/fix", "sensor_msgs/NavSatFix", "position"),
    "fix_accuracy": ("/fone_gps/acc", "std_msgs/Float32", "GPS accuracy"),
    "odometry": ("odometry/filtered", "nav_msgs/Odometry", "dead reckoning between fixes"),
    "cmd_vel": ("cmd_vel", "geometry_msgs/Twist", "driving (published)"),
    "initialpose": (
        "initialpose",
        "geometry_msgs/PoseWithCovarianceStamped",
        "where the robot was put (estimate reset)",
    ),
    "goal": ("move_base_simple/goal", "geometry_msgs/PoseStamped", "waypoint goals for move_base (published)"),
    "plan": ("plan", "nav_msgs/Path", "the planned path (intent), for rviz and recordings (published)"),
    "learned_map": ("spikenav/map", "visualization_msgs/MarkerArray", "the learned map, for rviz (published)"),
}

#: Roles the node listens to (the rest it publishes).
SENSOR_ROLES = ("scan", "feedback", "imu", "fix", "fix_accuracy", "odometry", "initialpose")
#: What the simulator publishes (``initialpose`` too, latched, at its start).
SIM_ROLES = ("scan", "feedback", "imu", "fix", "fix_accuracy", "odometry")

_TABLES = {"topics", "imu", "frame", "robot"}
_ENTRY_KEYS = {"name", "type"}
#: Roles of learn-bag's mapping that only recordings have (accepted, unused live).
_BAG_ONLY = {"fix_local", "calibration"}


class RobotTopics(Protocol):
    """What the node and its link read of a topic map: ROS 1's :class:`TopicMap` or ROS 2's ``Ros2Topics``."""

    @property
    def imu_upside_down(self) -> bool:
        """Whether the IMU is mounted upside down (``[imu] upside_down``; its roll then reads about +/-pi)."""

    @property
    def origin(self) -> tuple | None:
        """The geodetic origin ``(lat, lon)`` of the map frame (``[frame]``), or None to use the model's."""

    def name(self, role: str) -> str:
        """The topic name of ``role``."""

    def type_of(self, role: str) -> str:
        """The message type of ``role`` (``pkg/Type`` or ``pkg/msg/Type``)."""

    def robot_config(self) -> RobotConfig:
        """The robot's settings with the topic map's ``[robot]`` table applied."""

    def to_dict(self) -> dict:
        """The topic map as plain data (for run records)."""


@dataclass(frozen=True)
class TopicMap:
    """Resolved topic names by role; the message types are fixed per role (:data:`ROLES`).

    Examples
    --------
    >>> from spikenav.ros.ros1 import TopicMap, load_topics
    >>> topics = load_topics(None)
    >>> isinstance(topics, TopicMap), topics.name("fix")
    (True, '/fone_gps/fix')
    """

    names: dict
    robot: dict | None = None  # RobotConfig fields given in [robot]
    imu_upside_down: bool = False
    origin: tuple | None = None  # [frame] origin (lat, lon); None: the model's

    def robot_config(self) -> RobotConfig:
        """The shared robot's settings: the park's robot with the ``[robot]`` table applied."""
        from dataclasses import replace

        from spikenav.worlds.park.config import WorldConfig

        base = RobotConfig.from_world_config(WorldConfig())
        RobotConfig.from_dict(self.robot or {})  # unknown names raise here
        return replace(base, **(self.robot or {}))

    def name(self, role: str) -> str:
        """The topic name of ``role``."""
        return self.names[role]

    @staticmethod
    def type_of(role: str) -> str:
        """The ROS 1 message type of ``role`` (fixed per role, see :data:`ROLES`)."""
        return ROLES[role][1]

    def to_dict(self) -> dict:
        """Every role's topic name and type, ``{role: {"name": ..., "type": ...}}``."""
        return {role: {"name": self.names[role], "type": ROLES[role][1]} for role in ROLES}


def default_topics() -> TopicMap:
    """The authors' Jackal topic names."""
    return TopicMap({role: spec[0] for role, spec in ROLES.items()}, {})


def _check_name(role: str, name) -> str:
    if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
        raise TopicConfigError(f"topic for {role!r} must be a non-empty name without spaces, got {name!r}")
    return name


def topics_table(data: dict, tables: set[str], source: str) -> dict:
    """The ``[topics]`` table of a topic map's parsed TOML, which may hold only ``tables``.

    Raises
    ------
    TopicConfigError
        Another table, or ``topics`` not a table.
    """
    unknown = sorted(set(data) - tables)
    if unknown:
        raise TopicConfigError(
            f"{source}: unknown key(s) {', '.join(unknown)}; expected the tables {', '.join(sorted(tables))}"
        )
    table = data.get("topics", {})
    if not isinstance(table, dict):
        raise TopicConfigError(f"{source}: [topics] must be a table")
    return table


def parse_topics(data: dict, source: str = "topic map") -> TopicMap:
    """A :class:`TopicMap` from already-parsed TOML data.

    Raises
    ------
    TopicConfigError
        Unknown tables, roles or keys; a type other than the role's; a bad name.
    """
    table = topics_table(data, _TABLES, source)
    unknown = sorted(set(table) - set(ROLES) - _BAG_ONLY)
    if unknown:
        raise TopicConfigError(f"{source}: unknown topic role(s) {', '.join(unknown)}; known: {', '.join(ROLES)}")
    names = {role: spec[0] for role, spec in ROLES.items()}
    for role, entry in table.items():
        if role in _BAG_ONLY:
            continue
        if isinstance(entry, dict):
            bad = sorted(set(entry) - _ENTRY_KEYS)
            if bad:
                raise TopicConfigError(f"{source}: topics.{role}: unknown key(s) {', '.join(bad)}; use name and type")
            if "type" in entry and entry["type"] != ROLES[role][1]:
                raise TopicConfigError(
                    f"{source}: topics.{role} must be of type {ROLES[role][1]}, not {entry['type']!r}"
                )
            if "name" in entry:
                names[role] = _check_name(role, entry["name"])
        else:
            names[role] = _check_name(role, entry)
    imu = data.get("imu", {})
    if not isinstance(imu, dict) or set(imu) - {"upside_down"}:
        raise TopicConfigError(f"{source}: [imu] takes only upside_down")
    upside = imu.get("upside_down", False)
    if not isinstance(upside, bool):
        raise TopicConfigError(f"{source}: imu.upside_down must be true or false")
    frame = data.get("frame", {})
    if not isinstance(frame, dict) or set(frame) - {"origin"}:
        raise TopicConfigError(f"{source}: [frame] takes only origin")
    origin = frame.get("origin")
    if origin is not None:
        if not (
            isinstance(origin, list)
            and len(origin) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin)
            and -90 <= origin[0] <= 90
            and -180 <= origin[1] <= 180
        ):
            raise TopicConfigError(f"{source}: frame.origin must be [lat, lon] in degrees")
        origin = (float(origin[0]), float(origin[1]))
    robot = data.get("robot", {})
    if not isinstance(robot, dict):
        raise TopicConfigError(f"{source}: [robot] must be a table")
    from spikenav.robot.params import RobotConfigError

    try:
        TopicMap(names, robot).robot_config()
    except (RobotConfigError, TypeError) as exc:
        raise TopicConfigError(f"{source}: [robot]: {exc}") from None
    return TopicMap(names, dict(robot), upside, origin)


def load_topics(path: str | Path | None) -> TopicMap:
    """The topic map of a TOML file (None: the defaults).

    Raises
    ------
    TopicConfigError
        Missing or unreadable file, invalid TOML, unknown keys, wrong types.

    Examples
    --------
    >>> from spikenav.ros.ros1 import load_topics
    >>> topics = load_topics(None)
    >>> topics.name("imu"), topics.type_of("imu")
    ('/gx5/imu/data', 'sensor_msgs/Imu')
    """
    if path is None:
        return default_topics()
    return parse_topics(read_topic_file(path), source=str(path))


def read_topic_file(path: str | Path) -> dict:
    """The parsed TOML of a topic map file.

    Raises
    ------
    TopicConfigError
        Missing or unreadable file, invalid TOML.
    """
    p = Path(path)
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TopicConfigError(f"topic map {p} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TopicConfigError(f"cannot read topic map {p}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise TopicConfigError(f"topic map {p} is not valid TOML: {exc}") from None
