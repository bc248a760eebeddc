"""ROS message types for bags: the standard ones from ``rosbags`` plus ``jackal_msgs``, and builders.

``jackal_msgs`` is in no package; it is registered from its field list
(``../shared/formats/ros.md``, the Clearpath definitions) with ``rosbags``'
``get_types_from_msg``. :class:`Messages` builds the messages :mod:`spikenav.formats.bags.write`
writes, for ROS 1 (headers with ``seq``) or ROS 2.
"""

from __future__ import annotations

import numpy as np

from spikenav.formats.bags.rosbags_io import typestore as rosbags_typestore

FEEDBACK = "jackal_msgs/msg/Feedback"
DRIVE_FEEDBACK = "jackal_msgs/msg/DriveFeedback"

_JACKAL = {
    DRIVE_FEEDBACK: """float32 current
float32 bridge_temperature
float32 motor_temperature
float32 measured_speed
float32 measured_travel
bool driver_fault
""",
    FEEDBACK: """std_msgs/Header header
jackal_msgs/DriveFeedback[2] drivers
float32 pcb_temperature
float32 mcu_temperature
uint8 commanded_mode
uint8 actual_mode
""",
}

IMU = "sensor_msgs/msg/Imu"
SCAN = "sensor_msgs/msg/LaserScan"
NAVSATFIX = "sensor_msgs/msg/NavSatFix"
ODOMETRY = "nav_msgs/msg/Odometry"
PATH = "nav_msgs/msg/Path"
TWIST = "geometry_msgs/msg/Twist"
POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
STRING = "std_msgs/msg/String"


def typestore(ros1: bool):
    """A ``rosbags`` typestore (ROS 1 Noetic or the latest ROS 2) with ``jackal_msgs`` registered."""
    return rosbags_typestore("ros1" if ros1 else "ros2", _JACKAL)


class Messages:
    """Builders of the messages spikenav writes (stamps in integer nanoseconds).

    Parameters
    ----------
    ts : rosbags typestore (:func:`typestore`)
    ros1 : bool
        ROS 1 headers carry a ``seq`` counter.
    """

    def __init__(self, ts, ros1: bool):
        self.ts, self.ros1 = ts, ros1
        T = ts.types
        self.T = T
        self._seq = 0
        self._zero9 = np.zeros(9)
        self._cov36 = np.zeros(36)

    def header(self, t_ns: int, frame: str):
        """Return a ``std_msgs/Header`` stamped ``t_ns`` in ``frame`` (ROS 1: with the next ``seq``)."""
        T = self.T
        stamp = T["builtin_interfaces/msg/Time"](sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))
        if self.ros1:
            self._seq += 1
            return T["std_msgs/msg/Header"](seq=self._seq, stamp=stamp, frame_id=frame)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def _v3(self, x=0.0, y=0.0, z=0.0):
        return self.T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def _q(self, q):
        return self.T["geometry_msgs/msg/Quaternion"](x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))

    def _pose(self, x, y, q):
        T = self.T
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0), orientation=self._q(q)
        )

    def imu(self, t_ns, q, frame="imu_link"):
        """Orientation only (the covariances say the rates and accelerations are not given)."""
        unknown = np.zeros(9)
        unknown[0] = -1.0
        return self.T[IMU](
            header=self.header(t_ns, frame),
            orientation=self._q(q),
            orientation_covariance=self._zero9,
            angular_velocity=self._v3(),
            angular_velocity_covariance=unknown,
            linear_acceleration=self._v3(),
            linear_acceleration_covariance=unknown,
        )

    def scan(self, t_ns, ranges, angle_min, angle_increment, range_max, frame="base_laser", scan_time=0.1):
        """Return a ``sensor_msgs/LaserScan`` of ``ranges`` starting at ``angle_min``, ``angle_increment`` apart."""
        return self.T[SCAN](
            header=self.header(t_ns, frame),
            angle_min=float(angle_min),
            angle_max=float(angle_min + angle_increment * (len(ranges) - 1)),
            angle_increment=float(angle_increment),
            time_increment=0.0,
            scan_time=float(scan_time),
            range_min=0.05,
            range_max=float(range_max),
            ranges=np.asarray(ranges, np.float32),
            intensities=np.zeros(0, np.float32),
        )

    def navsatfix(self, t_ns, lat, lon, ok, sigma_m, frame="gps"):
        """Return a ``sensor_msgs/NavSatFix`` at ``lat``/``lon``; ``ok`` False: no fix; ``sigma_m``: the covariance."""
        T = self.T
        status = T["sensor_msgs/msg/NavSatStatus"](status=0 if ok else -1, service=1)
        cov = np.zeros(9)
        cov[0] = cov[4] = sigma_m**2
        cov[8] = (2 * sigma_m) ** 2
        return T[NAVSATFIX](
            header=self.header(t_ns, frame),
            status=status,
            latitude=float(lat),
            longitude=float(lon),
            altitude=0.0,
            position_covariance=cov,
            position_covariance_type=2 if ok else 0,
        )

    def odometry(self, t_ns, x, y, q, v, w, frame="map", child="base_link"):
        """Return a ``nav_msgs/Odometry`` at ``(x, y)`` with quaternion ``q``, speed ``v`` and turn rate ``w``."""
        T = self.T
        pose = T["geometry_msgs/msg/PoseWithCovariance"](pose=self._pose(x, y, q), covariance=self._cov36)
        twist = T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T[TWIST](linear=self._v3(v), angular=self._v3(0.0, 0.0, w)), covariance=self._cov36
        )
        return T[ODOMETRY](header=self.header(t_ns, frame), child_frame_id=child, pose=pose, twist=twist)

    def twist(self, v, w):
        """Return a ``geometry_msgs/Twist`` of forward speed ``v`` (m/s) and turn rate ``w`` (rad/s)."""
        return self.T[TWIST](linear=self._v3(v), angular=self._v3(0.0, 0.0, w))

    def feedback(self, t_ns, left, right, frame="base_link"):
        """Return the drive feedback message carrying the ``left`` and ``right`` motor currents."""
        T = self.T

        def drv(i):
            return T[DRIVE_FEEDBACK](
                current=float(i),
                bridge_temperature=30.0,
                motor_temperature=30.0,
                measured_speed=0.0,
                measured_travel=0.0,
                driver_fault=False,
            )

        return T[FEEDBACK](
            header=self.header(t_ns, frame),
            drivers=[drv(left), drv(right)],
            pcb_temperature=35.0,
            mcu_temperature=35.0,
            commanded_mode=1,
            actual_mode=1,
        )

    def pose_cov(self, t_ns, x, y, q, frame="map"):
        """Return a ``geometry_msgs/PoseWithCovarianceStamped`` at ``(x, y)``, quaternion ``q`` (zero covariance)."""
        T = self.T
        return T[POSE_COV](
            header=self.header(t_ns, frame),
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=self._pose(x, y, q), covariance=self._cov36),
        )

    def pose_stamped(self, t_ns, x, y, q=(0.0, 0.0, 0.0, 1.0), frame="map"):
        """Return a ``geometry_msgs/PoseStamped`` at ``(x, y)`` with quaternion ``q`` (default: no rotation)."""
        return self.T[POSE_STAMPED](header=self.header(t_ns, frame), pose=self._pose(x, y, q))

    def path(self, t_ns, xy, frame="map"):
        """Return a ``nav_msgs/Path`` through the ``(x, y)`` points of ``xy``, all stamped ``t_ns``."""
        return self.T[PATH](
            header=self.header(t_ns, frame), poses=[self.pose_stamped(t_ns, x, y, frame=frame) for x, y in xy]
        )

    def string(self, text):
        """Return a ``std_msgs/String`` holding ``text``."""
        return self.T[STRING](data=str(text))

    def serialize(self, msg) -> bytes:
        """Serialize ``msg`` as the bag stores it: ROS 1 wire format or CDR (ROS 2)."""
        if self.ros1:
            return self.ts.serialize_ros1(msg, msg.__msgtype__)
        return self.ts.serialize_cdr(msg, msg.__msgtype__)
