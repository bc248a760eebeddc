"""The ROS 2 Jazzy messages the node uses, as ``cyclonedds`` IDL structs with ROS 2's DDS names.

Each class follows its Jazzy ``.msg`` file field for field (ros2/common_interfaces, ros2/geometry2 ``tf2_msgs``,
ros2/rcl_interfaces ``builtin_interfaces`` and ``rosgraph_msgs``; Clearpath's ``clearpath_platform_msgs`` as its
Jazzy branch is quoted in ``docs/ros2.md``), and carries ROS 2's DDS type name: ``pkg/msg/Type`` is
``pkg::msg::dds_::Type_``. Fields default as in ROS 2 (zeros, empty strings, ``Quaternion.w = 1``), so ``Imu()`` is
a valid message. The bytes are plain little-endian CDR (XCDR1), as every ROS 2 RMW writes them;
``tests/ros2/test_ros2_cdr.py`` checks them against ``rosbags``' serializer for every type here.
"""

# No `from __future__ import annotations`: cyclonedds resolves the field annotations at run time.

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Annotated, Any, TypeVar

from spikenav.ros.ros2.cyclone import IdlStruct
from spikenav.ros.ros2.cyclone import idl_types as t

_Msg = TypeVar("_Msg")

# cyclonedds spells a fixed array ``t.array[T, n]`` and a sequence ``t.sequence[T]``; at run time those build exactly
# the ``Annotated[Sequence[T], t.array(T, n)]`` written out here, which mypy reads (without cyclonedds' mypy plugin).
#: A 3 x 3 covariance, row-major (``float64[9]``).
Covariance3 = Annotated[Sequence[t.float64], t.array(t.float64, 9)]
#: A 6 x 6 covariance, row-major (``float64[36]``).
Covariance6 = Annotated[Sequence[t.float64], t.array(t.float64, 36)]
#: ``float32[]``.
Float32s = Annotated[Sequence[t.float32], t.sequence(t.float32)]
#: ``uint8[]``.
Bytes = Annotated[Sequence[t.uint8], t.sequence(t.uint8)]


def dds_name(ros_type: str) -> str:
    """ROS 2's DDS type name of ``pkg/msg/Type`` (``pkg::msg::dds_::Type_``)."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def _zeros(n: int) -> list[float]:
    return field(default_factory=lambda: [0.0] * n)


def _list() -> list[Any]:
    return field(default_factory=list)


def _of(cls: Callable[[], _Msg]) -> _Msg:
    return field(default_factory=cls)


# Written out, not shared: cyclonedds derives the wire format from the declarations below, so messages of the same
# shape (stamped twins, poses with and without covariance) repeat lines: each class reads as its .msg, line by line.
@dataclass
class Time(IdlStruct, typename=dds_name("builtin_interfaces/msg/Time")):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Duration(IdlStruct, typename=dds_name("builtin_interfaces/msg/Duration")):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header(IdlStruct, typename=dds_name("std_msgs/msg/Header")):
    stamp: Time = _of(Time)
    frame_id: str = ""


@dataclass
class Float32(IdlStruct, typename=dds_name("std_msgs/msg/Float32")):
    """One ``float32`` value (the GPS accuracy topic)."""

    data: t.float32 = 0.0


@dataclass
class ColorRGBA(IdlStruct, typename=dds_name("std_msgs/msg/ColorRGBA")):
    r: t.float32 = 0.0
    g: t.float32 = 0.0
    b: t.float32 = 0.0
    a: t.float32 = 0.0


@dataclass
class Clock(IdlStruct, typename=dds_name("rosgraph_msgs/msg/Clock")):
    """The simulation's time, published on ``/clock``."""

    clock: Time = _of(Time)


@dataclass
class Vector3(IdlStruct, typename=dds_name("geometry_msgs/msg/Vector3")):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Point(IdlStruct, typename=dds_name("geometry_msgs/msg/Point")):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename=dds_name("geometry_msgs/msg/Quaternion")):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@dataclass
class Pose(IdlStruct, typename=dds_name("geometry_msgs/msg/Pose")):
    position: Point = _of(Point)
    orientation: Quaternion = _of(Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename=dds_name("geometry_msgs/msg/PoseStamped")):
    """A pose in a frame at a time (Nav2 goals, the poses of a path)."""

    header: Header = _of(Header)
    pose: Pose = _of(Pose)


# Written out, not shared: its .msg's fields, in its order (see above).
@dataclass
class PoseWithCovariance(IdlStruct, typename=dds_name("geometry_msgs/msg/PoseWithCovariance")):
    pose: Pose = _of(Pose)
    covariance: Covariance6 = _zeros(36)


@dataclass
class PoseWithCovarianceStamped(IdlStruct, typename=dds_name("geometry_msgs/msg/PoseWithCovarianceStamped")):
    """A pose with covariance in a frame at a time (``initialpose``, ``amcl_pose``)."""

    header: Header = _of(Header)
    pose: PoseWithCovariance = _of(PoseWithCovariance)


@dataclass
class Twist(IdlStruct, typename=dds_name("geometry_msgs/msg/Twist")):
    """A linear and an angular velocity (``cmd_vel``)."""

    linear: Vector3 = _of(Vector3)
    angular: Vector3 = _of(Vector3)


@dataclass
class TwistStamped(IdlStruct, typename=dds_name("geometry_msgs/msg/TwistStamped")):
    """A twist in a frame at a time (``cmd_vel`` of controllers that take it stamped)."""

    header: Header = _of(Header)
    twist: Twist = _of(Twist)


# Written out, not shared: its .msg's fields, in its order (see above).
@dataclass
class TwistWithCovariance(IdlStruct, typename=dds_name("geometry_msgs/msg/TwistWithCovariance")):
    twist: Twist = _of(Twist)
    covariance: Covariance6 = _zeros(36)


@dataclass
class Transform(IdlStruct, typename=dds_name("geometry_msgs/msg/Transform")):
    translation: Vector3 = _of(Vector3)
    rotation: Quaternion = _of(Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename=dds_name("geometry_msgs/msg/TransformStamped")):
    header: Header = _of(Header)
    child_frame_id: str = ""
    transform: Transform = _of(Transform)


@dataclass
class TFMessage(IdlStruct, typename=dds_name("tf2_msgs/msg/TFMessage")):
    """The transforms of one ``/tf`` or ``/tf_static`` message."""

    transforms: Annotated[Sequence[TransformStamped], t.sequence(TransformStamped)] = _list()


@dataclass
class Imu(IdlStruct, typename=dds_name("sensor_msgs/msg/Imu")):
    """Orientation, angular velocity and linear acceleration with their covariances (slope and heading)."""

    header: Header = _of(Header)
    orientation: Quaternion = _of(Quaternion)
    orientation_covariance: Covariance3 = _zeros(9)
    angular_velocity: Vector3 = _of(Vector3)
    angular_velocity_covariance: Covariance3 = _zeros(9)
    linear_acceleration: Vector3 = _of(Vector3)
    linear_acceleration_covariance: Covariance3 = _zeros(9)


@dataclass
class LaserScan(IdlStruct, typename=dds_name("sensor_msgs/msg/LaserScan")):
    """One planar laser scan: ranges from ``angle_min`` in steps of ``angle_increment`` (obstacles and blocking)."""

    header: Header = _of(Header)
    angle_min: t.float32 = 0.0
    angle_max: t.float32 = 0.0
    angle_increment: t.float32 = 0.0
    time_increment: t.float32 = 0.0
    scan_time: t.float32 = 0.0
    range_min: t.float32 = 0.0
    range_max: t.float32 = 0.0
    ranges: Float32s = _list()
    intensities: Float32s = _list()


@dataclass
class NavSatStatus(IdlStruct, typename=dds_name("sensor_msgs/msg/NavSatStatus")):
    status: t.int8 = 0
    service: t.uint16 = 0


@dataclass
class NavSatFix(IdlStruct, typename=dds_name("sensor_msgs/msg/NavSatFix")):
    """A GNSS position (degrees, metres above the ellipsoid) with its covariance (the robot's position)."""

    header: Header = _of(Header)
    status: NavSatStatus = _of(NavSatStatus)
    latitude: t.float64 = 0.0
    longitude: t.float64 = 0.0
    altitude: t.float64 = 0.0
    position_covariance: Covariance3 = _zeros(9)
    position_covariance_type: t.uint8 = 0


@dataclass
class CompressedImage(IdlStruct, typename=dds_name("sensor_msgs/msg/CompressedImage")):
    header: Header = _of(Header)
    format: str = ""
    data: Bytes = _list()


@dataclass
class Odometry(IdlStruct, typename=dds_name("nav_msgs/msg/Odometry")):
    """Pose and twist estimates of ``child_frame_id`` in ``header.frame_id`` (dead reckoning)."""

    header: Header = _of(Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = _of(PoseWithCovariance)
    twist: TwistWithCovariance = _of(TwistWithCovariance)


@dataclass
class Path(IdlStruct, typename=dds_name("nav_msgs/msg/Path")):
    """A sequence of stamped poses: the planned path (``plan``)."""

    header: Header = _of(Header)
    poses: Annotated[Sequence[PoseStamped], t.sequence(PoseStamped)] = _list()


@dataclass
class UVCoordinate(IdlStruct, typename=dds_name("visualization_msgs/msg/UVCoordinate")):
    u: t.float32 = 0.0
    v: t.float32 = 0.0


@dataclass
class MeshFile(IdlStruct, typename=dds_name("visualization_msgs/msg/MeshFile")):
    filename: str = ""
    data: Bytes = _list()


@dataclass
class Marker(IdlStruct, typename=dds_name("visualization_msgs/msg/Marker")):
    # constants of the .msg (plain class attributes, not fields)
    LINE_LIST, SPHERE_LIST, ADD, DELETEALL = 5, 7, 0, 3
    header: Header = _of(Header)
    ns: str = ""
    id: t.int32 = 0
    type: t.int32 = 0
    action: t.int32 = 0
    pose: Pose = _of(Pose)
    scale: Vector3 = _of(Vector3)
    color: ColorRGBA = _of(ColorRGBA)
    lifetime: Duration = _of(Duration)
    frame_locked: bool = False
    points: Annotated[Sequence[Point], t.sequence(Point)] = _list()
    colors: Annotated[Sequence[ColorRGBA], t.sequence(ColorRGBA)] = _list()
    texture_resource: str = ""
    texture: CompressedImage = _of(CompressedImage)
    uv_coordinates: Annotated[Sequence[UVCoordinate], t.sequence(UVCoordinate)] = _list()
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = _of(MeshFile)
    mesh_use_embedded_materials: bool = False


@dataclass
class MarkerArray(IdlStruct, typename=dds_name("visualization_msgs/msg/MarkerArray")):
    """Markers sent together: the learned map (``learned_map``)."""

    markers: Annotated[Sequence[Marker], t.sequence(Marker)] = _list()


@dataclass
class DriveFeedback(IdlStruct, typename=dds_name("clearpath_platform_msgs/msg/DriveFeedback")):
    current: t.float32 = 0.0
    duty_cycle: t.float32 = 0.0
    bridge_temperature: t.float32 = 0.0
    motor_temperature: t.float32 = 0.0
    measured_velocity: t.float32 = 0.0
    measured_travel: t.float32 = 0.0
    driver_fault: bool = False


@dataclass
class Feedback(IdlStruct, typename=dds_name("clearpath_platform_msgs/msg/Feedback")):
    """The Clearpath platform's drive feedback: both drivers and the drive mode (the current drawn)."""

    header: Header = _of(Header)
    drivers: Annotated[Sequence[DriveFeedback], t.array(DriveFeedback, 2)] = field(
        default_factory=lambda: [DriveFeedback(), DriveFeedback()]
    )
    commanded_mode: t.int8 = 0
    actual_mode: t.int8 = 0


#: ROS 2 type name -> class, every type the node and the simulator use (nested ones included).
TYPES: dict[str, type] = {
    f"{pkg}/msg/{cls.__name__}": cls
    for pkg, classes in (
        ("builtin_interfaces", (Time, Duration)),
        ("std_msgs", (Header, Float32, ColorRGBA)),
        ("rosgraph_msgs", (Clock,)),
        (
            "geometry_msgs",
            (
                Vector3,
                Point,
                Quaternion,
                Pose,
                PoseStamped,
                PoseWithCovariance,
                PoseWithCovarianceStamped,
                Twist,
                TwistStamped,
                TwistWithCovariance,
                Transform,
                TransformStamped,
            ),
        ),
        ("tf2_msgs", (TFMessage,)),
        ("sensor_msgs", (Imu, LaserScan, NavSatStatus, NavSatFix, CompressedImage)),
        ("nav_msgs", (Odometry, Path)),
        ("visualization_msgs", (UVCoordinate, MeshFile, Marker, MarkerArray)),
        ("clearpath_platform_msgs", (DriveFeedback, Feedback)),
    )
    for cls in classes
}

#: The message types sent as topics (the rest only occur nested).
TOPIC_TYPES = (
    "rosgraph_msgs/msg/Clock",
    "std_msgs/msg/Float32",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "geometry_msgs/msg/TwistStamped",
    "geometry_msgs/msg/Twist",
    "tf2_msgs/msg/TFMessage",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/LaserScan",
    "sensor_msgs/msg/NavSatFix",
    "nav_msgs/msg/Odometry",
    "nav_msgs/msg/Path",
    "visualization_msgs/msg/MarkerArray",
    "clearpath_platform_msgs/msg/Feedback",
)


def ros_type(cls: type) -> str:
    """The ROS 2 type name (``pkg/msg/Type``) of a message class here."""
    return next(k for k, v in TYPES.items() if v is cls)


def stamp(ns: int) -> Time:
    """A ``builtin_interfaces/Time`` of integer nanoseconds (clamped at 0)."""
    ns = max(int(ns), 0)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


#: The classes :mod:`spikenav.ros.ros1.viz` builds the plan and the learned map with.
VIZ_CLASSES = {
    "Point": Point,
    "PoseStamped": PoseStamped,
    "Path": Path,
    "ColorRGBA": ColorRGBA,
    "Marker": Marker,
    "MarkerArray": MarkerArray,
}
