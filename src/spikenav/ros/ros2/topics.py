"""Which ROS 2 topics the node and the simulator use, and where the robot's pose comes from.

A TOML file like ``spikenav ros``'s (:mod:`spikenav.ros.ros1.topics`; its ``[imu]``, ``[frame]`` and
``[robot]`` tables are the same and checked by the same code), with ROS 2 types and a
``[pose]`` table::

    [topics]
    imu = "sensors/imu_0/data"             # relative: under --namespace
    cmd_vel = { name = "cmd_vel", type = "geometry_msgs/msg/TwistStamped" }
    [pose]
    source = "tf"          # "gps" (NavSatFix at [frame] origin), "tf" (map -> odom -> base_link) or "amcl"
    map_frame = "map"
    odom_frame = "odom"    # informative: the chain is followed whatever frames lie between
    base_frame = "base_link"

Defaults are Clearpath's ROS 2 (Jazzy) platform API, relative to the robot's namespace
(``spikenav/ros2/clearpath_jackal.toml`` spells every one out). Each role has one message
type, except ``cmd_vel`` (``TwistStamped``, Jazzy's, or ``Twist``, older stacks'). Unknown
tables, roles or keys are refused with one line naming them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from spikenav.robot.params import RobotConfig
from spikenav.ros.ros1.topics import TopicConfigError, parse_topics, read_topic_file, topics_table

# Written out, not shared: a data table shaped like ROS 1's (ros1/topics.py) on purpose, the same
# roles with a Clearpath ROS 2 Jackal's names and ROS 2's types.
#: role -> (default name, ROS 2 type, what for).
ROLES: dict[str, tuple[str, str, str]] = {
    "scan": ("sensors/lidar2d_0/scan", "sensor_msgs/msg/LaserScan", "obstacles and blocking"),
    "feedback": ("platform/motors/feedback", "clearpath_platform_msgs/msg/Feedback", "current drawn"),
    "imu": ("sensors/imu_0/data", "sensor_msgs/msg/Imu", "slope (roll, pitch) and heading"),
    "fix": ("sensors/gps_0/fix", "sensor_msgs/msg/NavSatFix", "position (pose source gps)"),
    "odometry": ("platform/odom/filtered", "nav_msgs/msg/Odometry", "dead reckoning between poses"),
    "amcl_pose": ("amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped", "position (pose source amcl)"),
    "tf": ("tf", "tf2_msgs/msg/TFMessage", "position (pose source tf)"),
    "tf_static": ("tf_static", "tf2_msgs/msg/TFMessage", "position (pose source tf), static transforms"),
    "initialpose": ("initialpose", "geometry_msgs/msg/PoseWithCovarianceStamped", "where the robot was put"),
    "clock": ("/clock", "rosgraph_msgs/msg/Clock", "robot time under --use-sim-time"),
    "cmd_vel": ("cmd_vel", "geometry_msgs/msg/TwistStamped", "driving (published)"),
    "goal": ("goal_pose", "geometry_msgs/msg/PoseStamped", "waypoint goals for Nav2 (published)"),
    "plan": ("spikenav/plan", "nav_msgs/msg/Path", "the planned path, map frame (published)"),
    "learned_map": ("spikenav/learned_map", "visualization_msgs/msg/MarkerArray", "the learned layers (published)"),
}
#: Roles whose type may be chosen (the first is the default).
TYPE_CHOICES = {"cmd_vel": ("geometry_msgs/msg/TwistStamped", "geometry_msgs/msg/Twist")}
#: What every pose source reads (besides IMU, scan, feedback and odometry).
POSE_SOURCES = {"gps": ("fix",), "tf": ("tf", "tf_static"), "amcl": ("amcl_pose",)}
PUBLISHED = ("cmd_vel", "goal", "plan", "learned_map")
_TABLES = {"topics", "imu", "frame", "robot", "pose"}
_POSE_KEYS = {"source", "map_frame", "odom_frame", "base_frame"}


def full_type(name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` as ``pkg/msg/Type``."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


@dataclass(frozen=True)
class Ros2Topics:
    """Resolved names (relative ones go under the namespace), types and the pose source.

    Examples
    --------
    >>> from spikenav.ros.ros2 import load_ros2_topics
    >>> topics = load_ros2_topics(None)
    >>> topics.position_role(), topics.frames["base"]
    ('fix', 'base_link')
    """

    names: dict
    types: dict
    robot: dict = field(default_factory=dict)
    imu_upside_down: bool = False
    origin: tuple | None = None
    pose_source: str = "gps"
    frames: dict = field(default_factory=lambda: {"map": "map", "odom": "odom", "base": "base_link"})

    def name(self, role: str) -> str:
        """The topic name of ``role``."""
        return self.names[role]

    def type_of(self, role: str) -> str:
        """The ROS 2 message type of ``role`` (``pkg/msg/Type``)."""
        return self.types[role]

    def position_role(self) -> str:
        """The role whose messages give the position (``fix``, ``tf`` or ``amcl_pose``)."""
        return POSE_SOURCES[self.pose_source][0]

    def sensor_roles(self) -> tuple[str, ...]:
        """Roles read: the four sensors, the pose source's topics and ``initialpose``."""
        return ("scan", "feedback", "imu", "odometry", *POSE_SOURCES[self.pose_source], "initialpose")

    def robot_config(self) -> RobotConfig:
        """The robot's settings: the park's robot with the ``[robot]`` table applied."""
        from dataclasses import replace

        from spikenav.worlds.park.config import WorldConfig

        return replace(RobotConfig.from_world_config(WorldConfig()), **(self.robot or {}))

    def to_dict(self) -> dict:
        """The topic map as plain data: every role's name and type, and the pose source and frames."""
        return {
            "topics": {r: {"name": self.names[r], "type": self.types[r]} for r in ROLES},
            "pose": {"source": self.pose_source, **{f"{k}_frame": v for k, v in self.frames.items()}},
        }


def _entry(role: str, entry, source: str) -> tuple[str | None, str | None]:
    if isinstance(entry, dict):
        bad = sorted(set(entry) - {"name", "type"})
        if bad:
            raise TopicConfigError(f"{source}: topics.{role}: unknown key(s) {', '.join(bad)}; use name and type")
        name, typ = entry.get("name"), entry.get("type")
    else:
        name, typ = entry, None
    if name is not None and (
        not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name) or name.startswith("~")
    ):
        raise TopicConfigError(f"{source}: topic for {role!r} must be a ROS 2 name without spaces, got {name!r}")
    if typ is not None:
        choices = TYPE_CHOICES.get(role, (ROLES[role][1],))
        if not isinstance(typ, str) or full_type(typ) not in choices:
            raise TopicConfigError(f"{source}: topics.{role} must be of type {' or '.join(choices)}, not {typ!r}")
        typ = full_type(typ)
    return name, typ


def _pose(table, source: str) -> tuple[str, dict]:
    if not isinstance(table, dict) or set(table) - _POSE_KEYS:
        raise TopicConfigError(f"{source}: [pose] takes only {', '.join(sorted(_POSE_KEYS))}")
    src = table.get("source", "gps")
    if src not in POSE_SOURCES:
        raise TopicConfigError(f"{source}: pose.source must be one of {', '.join(POSE_SOURCES)}, not {src!r}")
    frames = {}
    for k in ("map", "odom", "base"):
        v = table.get(f"{k}_frame", {"map": "map", "odom": "odom", "base": "base_link"}[k])
        if not isinstance(v, str) or not v.strip() or any(c.isspace() for c in v):
            raise TopicConfigError(f"{source}: pose.{k}_frame must be a frame name, got {v!r}")
        frames[k] = v.lstrip("/")
    return src, frames


def parse_ros2_topics(data: dict, source: str = "topic map") -> Ros2Topics:
    """A :class:`Ros2Topics` of parsed TOML data.

    Raises
    ------
    TopicConfigError
    """
    table = topics_table(data, _TABLES, source)
    bad = sorted(set(table) - set(ROLES))
    if bad:
        raise TopicConfigError(f"{source}: unknown topic role(s) {', '.join(bad)}; known: {', '.join(ROLES)}")
    names = {r: spec[0] for r, spec in ROLES.items()}
    types = {r: spec[1] for r, spec in ROLES.items()}
    for role, entry in table.items():
        name, typ = _entry(role, entry, source)
        names[role] = name or names[role]
        types[role] = typ or types[role]
    shared = parse_topics({k: data[k] for k in ("imu", "frame", "robot") if k in data}, source)
    src, frames = _pose(data.get("pose", {}), source)
    return Ros2Topics(names, types, dict(shared.robot or {}), shared.imu_upside_down, shared.origin, src, frames)


def load_ros2_topics(path: str | Path | None) -> Ros2Topics:
    """The topic map of a TOML file (None: the defaults).

    Raises
    ------
    TopicConfigError

    Examples
    --------
    >>> from spikenav.ros.ros2 import load_ros2_topics
    >>> topics = load_ros2_topics(None)
    >>> topics.type_of("imu"), topics.pose_source
    ('sensor_msgs/msg/Imu', 'gps')
    """
    if path is None:
        return parse_ros2_topics({})
    return parse_ros2_topics(read_topic_file(path), source=str(path))


def clearpath_file() -> Path:
    """The ready topic map of a Clearpath ROS 2 Jackal (``clearpath_jackal.toml``)."""
    return Path(__file__).with_name("clearpath_jackal.toml")
