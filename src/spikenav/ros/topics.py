"""Which topics the node and the simulator use: names (and types) from a TOML file.

Defaults are the authors' Jackal (``shared/formats/ros.md``). A file changes any of them::

    # topics.toml
    [topics]
    fix = "/gps/fix"                                   # a name ...
    scan = { name = "/front/scan", type = "sensor_msgs/LaserScan" }   # ... or name and type
    imu = { name = "/imu/data", upside_down = true }   # the authors' IMU was mounted upside down

Each role has one message type (the node decodes exactly that); a ``type`` given for a
role must be it. An optional ``[robot]`` table sets the shared robot's settings
(:class:`spikenav.robot.RobotConfig` fields: reach, timeout, LiDAR window, guards); the
default is the simulated park's robot. Unknown tables, roles or keys are refused with one
line naming them, so a misspelt topic never silently falls back to a default.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..errors import SpikenavError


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
    "initialpose": ("/initialpose", "geometry_msgs/PoseWithCovarianceStamped", "where the robot was put (estimate reset)"),
    "goal": ("move_base_simple/goal", "geometry_msgs/PoseStamped", "waypoint goals for move_base (published)"),
    "path": ("spikenav/path", "nav_msgs/Path", "the planned path, for rviz (published)"),
    "learned_map": ("spikenav/map", "visualization_msgs/MarkerArray", "the learned map, for rviz (published)"),
}

#: Roles the node listens to (the rest it publishes).
SENSOR_ROLES = ("scan", "feedback", "imu", "fix", "fix_accuracy", "odometry", "initialpose")
#: What the simulator publishes (``initialpose`` too, latched, at its start).
SIM_ROLES = ("scan", "feedback", "imu", "fix", "fix_accuracy", "odometry")

_TABLES = {"topics", "robot"}
_ENTRY_KEYS = {"name", "type"}
_IMU_KEYS = {"name", "type", "upside_down"}


@dataclass(frozen=True)
class TopicMap:
    """Resolved topic names by role; ``types`` are the message types (fixed per role)."""

    names: dict
    robot: dict = None  # RobotConfig fields given in [robot]
    imu_upside_down: bool = False

    def robot_config(self):
        """The shared robot's settings: the park's robot with the ``[robot]`` table applied."""
        from dataclasses import replace

        from ..robot.params import RobotConfig
        from ..world.config import WorldConfig

        base = RobotConfig.from_world_config(WorldConfig())
        RobotConfig.from_dict(self.robot or {})  # unknown names raise here
        return replace(base, **(self.robot or {}))

    def name(self, role: str) -> str:
        return self.names[role]

    @staticmethod
    def type_of(role: str) -> str:
        return ROLES[role][1]

    def to_dict(self) -> dict:
        return {role: {"name": self.names[role], "type": ROLES[role][1]} for role in ROLES}


def default_topics() -> TopicMap:
    """The authors' Jackal topic names."""
    return TopicMap({role: spec[0] for role, spec in ROLES.items()}, {})


def _check_name(role: str, name) -> str:
    if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
        raise TopicConfigError(f"topic for {role!r} must be a non-empty name without spaces, got {name!r}")
    return name


def parse_topics(data: dict, source: str = "topic map") -> TopicMap:
    """A :class:`TopicMap` from already-parsed TOML data.

    Raises
    ------
    TopicConfigError
        Unknown tables, roles or keys; a type other than the role's; a bad name.
    """
    unknown = sorted(set(data) - _TABLES)
    if unknown:
        raise TopicConfigError(f"{source}: unknown key(s) {', '.join(unknown)}; expected [topics] and [robot] tables")
    table = data.get("topics", {})
    if not isinstance(table, dict):
        raise TopicConfigError(f"{source}: [topics] must be a table")
    unknown = sorted(set(table) - set(ROLES))
    if unknown:
        raise TopicConfigError(f"{source}: unknown topic role(s) {', '.join(unknown)}; known: {', '.join(ROLES)}")
    names = {role: spec[0] for role, spec in ROLES.items()}
    upside = False
    for role, entry in table.items():
        if isinstance(entry, dict):
            allowed = _IMU_KEYS if role == "imu" else _ENTRY_KEYS
            bad = sorted(set(entry) - allowed)
            if bad:
                raise TopicConfigError(f"{source}: topics.{role}: unknown key(s) {', '.join(bad)}; "
                                       f"use {', '.join(sorted(allowed))}")
            if role == "imu" and "upside_down" in entry:
                if not isinstance(entry["upside_down"], bool):
                    raise TopicConfigError(f"{source}: topics.imu.upside_down must be true or false")
                upside = entry["upside_down"]
            if "type" in entry and entry["type"] != ROLES[role][1]:
                raise TopicConfigError(f"{source}: topics.{role} must be of type {ROLES[role][1]}, "
                                       f"not {entry['type']!r}")
            if "name" in entry:
                names[role] = _check_name(role, entry["name"])
        else:
            names[role] = _check_name(role, entry)
    robot = data.get("robot", {})
    if not isinstance(robot, dict):
        raise TopicConfigError(f"{source}: [robot] must be a table")
    from ..robot.params import RobotConfigError

    try:
        TopicMap(names, robot).robot_config()
    except (RobotConfigError, TypeError) as exc:
        raise TopicConfigError(f"{source}: [robot]: {exc}") from None
    return TopicMap(names, dict(robot), upside)


def load_topics(path: str | Path | None) -> TopicMap:
    """The topic map of a TOML file (None: the defaults).

    Raises
    ------
    TopicConfigError
        Missing or unreadable file, invalid TOML, unknown keys, wrong types.
    """
    if path is None:
        return default_topics()
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TopicConfigError(f"topic map {p} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TopicConfigError(f"cannot read topic map {p}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise TopicConfigError(f"topic map {p} is not valid TOML: {exc}") from None
    return parse_topics(data, source=str(p))
