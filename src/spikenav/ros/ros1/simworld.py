"""The park behind ``spikenav ros sim``: physics and sensors one tick at a time, as messages.

The world is built exactly as ``spikenav train --seed S`` builds it (the same split of the
one seed, the same calibration drives, the same reset), so the waypoints, the terrain, the
world's truth and the robot's first waypoint are the training run's. Each tick is the park's
own two halves (:func:`spikenav.worlds.park.sense.sense_tick` before the command,
:func:`~spikenav.worlds.park.act.act_tick` after it), with the command coming from ROS.

Rates: the park simulates its sensors once per 10 Hz tick. The IMU (100 Hz), the driver
feedback and the odometry (50 Hz) are published at ``ros.md``'s rates by repeating the tick's
sample with stamps spread over the tick (a zero-order hold, as a driver republishing its last
reading); the scan goes out once per tick (10 Hz), the fix every ``gps_period_ticks``
(5 Hz) with its accuracy on ``fix_accuracy``. ``rates`` can lower the repeats (e.g. for tests).
"""

from __future__ import annotations

import math

import numpy as np

from spikenav.core.layers import STANDARD_LAYERS, CostLayers
from spikenav.learning.agent import TrainConfig, start_world
from spikenav.model import Model
from spikenav.robot.drive import Robot
from spikenav.robot.frames import GPS_FRAME, IMU_FRAME, LASER_FRAME, SENSOR_FRAMES
from spikenav.robot.units import Quat, body_rates, specific_force
from spikenav.ros.ros1 import convert
from spikenav.worlds.park import tick
from spikenav.worlds.park.act import act_tick
from spikenav.worlds.park.config import WorldConfigError
from spikenav.worlds.park.faults import SensorFaults
from spikenav.worlds.park.indices import FOV_MIN, LIDAR_STEP, N_BEAMS, PSI, SCAN_MISSING, SCAN_ZERO, T, X, Y
from spikenav.worlds.park.sense import sense_tick
from spikenav.worlds.park.world import World

#: Messages per 10 Hz tick for each stream (ros.md: IMU 100 Hz, feedback and odometry 50 Hz).
DEFAULT_REPEATS = {"imu": 10, "feedback": 5, "odometry": 5}
GPS_ACCURACY_M = 1.2  # the authors' GPS: about 1.2 m
#: range_max (m) of the Jackal's LiDAR (SICK LMS111) in the scan messages (range_min: the robot's).
LIDAR_RANGE_M = 20.0


class SimWorld:
    """A park world stepped by external commands (:meth:`sense`, :meth:`act`).

    Parameters
    ----------
    name : str
        World name (``park``).
    seed : int
        The run seed, split as by ``spikenav train``.
    faults : str, optional
        A ``--faults`` spec.
    repeats : dict, optional
        Messages per tick for ``imu``, ``feedback``, ``odometry`` (default :data:`DEFAULT_REPEATS`).
    """

    def __init__(self, name: str = "park", seed: int = 0, faults: str | None = None, repeats: dict | None = None):
        f = SensorFaults.parse(faults) if faults else SensorFaults()
        self.config = TrainConfig(world=name, seed=int(seed), faults=f.to_dict())
        self.config.validate()
        world, _agent_rng = start_world(self.config)
        if not isinstance(world, World):  # the ticks below step the park's own state vectors
            raise WorldConfigError(f"spikenav ros sim runs park worlds, not {name!r}")
        self.world: World = world
        self.graph = self.world.graph
        self.repeats = {**DEFAULT_REPEATS, **(repeats or {})}
        self._tv = np.zeros(tick.N_TV)
        self._lohi = np.empty(2, np.int64)
        w = self.world
        self._rrow = np.full(int(w._P[N_BEAMS]), np.inf)
        self._tick = 0
        self._cal_done = False
        self.goal_robot: Robot | None = None  # the move_base stand-in's own robot (goal mode)
        self._q_prev: Quat | None = None  # the IMU's orientation at the last tick (its gyro differences it)
        self._motion = (0.0, 0.0, 0.0)  # wheel speed now, a tick before, and the turn rate (m/s, rad/s)

    def start(self) -> None:
        """Bring the park to where ``spikenav train`` starts its first trial (calibration, reset)."""
        if not self._cal_done:
            self.world.calibrate(n_drives=self.config.calibration_drives)
            self.world.reset()
            self._cal_done = True
        self._t0, self._tick = self.time_s, 0

    def start_model(self) -> Model:
        """The untrained map of this park (what ``spikenav train`` starts from)."""
        return Model(
            self.graph,
            CostLayers(self.graph.n_edges, STANDARD_LAYERS),
            meta={"source": "spikenav ros sim", "world": self.config.world, "seed": self.config.seed},
        )

    @property
    def time_s(self) -> float:
        """Simulated seconds (the park's clock)."""
        return float(self.world._W[T])

    @property
    def time_ns(self) -> int:
        """Simulated nanoseconds since the start, counted in whole ticks (exact stamps)."""
        return int(round(self._t0 * 1e9)) + self._tick * int(round(self.world.config.dt_s * 1e9))

    @property
    def pose(self) -> tuple[float, float, float]:
        """True (x, y, heading)."""
        W = self.world._W
        return float(W[X]), float(W[Y]), float(W[PSI])

    # ------------------------------------------------------------------ one tick
    def sense(self) -> dict:
        """The park's readings at the start of a tick: ``imu`` (roll, pitch, yaw), ``scan`` (ranges
        or None when missing), ``fix`` ((x, y) possibly NaN, or None between fixes).
        """
        w = self.world
        hit = w._hit
        sense_tick(
            w._W,
            w._P,
            w.layout.heights,
            w.layout.tg,
            w.layout.surface,
            w._surf,
            w._circ,
            w._peds,
            w.layout.road,
            w.layout.road_cum,
            w.rng,
            hit,
            self._lohi,
            w._pxy,
            w._F,
            w._fc,
            True,
            self._rrow,
            self._tv,
        )
        tv = self._tv
        scan = None
        if tv[tick.TV_SCAN] == 0:
            lo, hi = int(self._lohi[0]), int(self._lohi[1])
            if hi >= lo:
                hit[lo : hi + 1] = 0
            lo_m = np.nextafter(np.float32(w.robot_config.scan_min_m), np.float32(np.inf))
            hi_m = np.nextafter(np.float32(w.robot_config.scan_max_m), np.float32(0))
            scan = self._rrow.astype(np.float32)
            finite = np.isfinite(scan)
            np.clip(scan, lo_m, hi_m, out=scan, where=finite)
        elif tv[tick.TV_SCAN] == SCAN_ZERO:
            scan = np.zeros(self._rrow.shape[0], np.float32)
        else:
            assert tv[tick.TV_SCAN] == SCAN_MISSING
        fix = (float(tv[tick.TV_FX]), float(tv[tick.TV_FY])) if tv[tick.TV_FIX] > 0.5 else None
        return {
            "imu": (float(tv[tick.TV_RM]), float(tv[tick.TV_PM]), float(tv[tick.TV_PSIM])),
            "imu_q": (float(tv[tick.TV_QX]), float(tv[tick.TV_QY]), float(tv[tick.TV_QZ]), float(tv[tick.TV_QW])),
            "scan": scan,
            "fix": fix,
        }

    def act(self, v: float, w_: float) -> tuple[float, float, float]:
        """Apply (v, w) for one tick: (left A, right A, wheel speed m/s); the clock advances."""
        w = self.world
        act_tick(
            w._W,
            w._P,
            float(v),
            float(w_),
            w._surf,
            w._circ,
            w._coll,
            w._closed_xy,
            False,
            1.0,
            0.0,
            0.0,
            w.rng,
            w._F,
            w._fc,
            self._tv,
        )
        self._tick += 1
        w._W[T] = self._t0 + self._tick * w.config.dt_s
        return float(self._tv[tick.TV_IL]), float(self._tv[tick.TV_IR]), float(self._tv[tick.TV_ODO])

    _t0 = 0.0

    # ------------------------------------------------------------------ messages
    def sensor_messages(self, r: dict, stamp: int, classes: dict) -> list[tuple[str, int, object]]:
        """ROS messages of :meth:`sense`'s readings, stamped ``stamp`` ns (the tick's end).

        The IMU is repeated back over the second half of the tick, after the previous tick's
        driver feedback and odometry (:meth:`motion_messages`), so a node that uses messages in
        stamp order reads them in the park's own order: motion, then IMU, scan and fix.
        """
        out = []
        q = r["imu_q"]  # what the park's IMU reports
        qx, qy, qz, qw = q
        dt = int(round(self.world.config.dt_s * 1e9))
        gyro, acc = self._inertial(q, dt / 1e9)
        n = max(int(self.repeats["imu"]), 1)
        for k in range(n):  # the last one at the tick's stamp, so the tick's reading is the newest
            m = classes["imu"]()
            m.header.frame_id = IMU_FRAME
            m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = qx, qy, qz, qw
            m.orientation_covariance = [1e-5, 0, 0, 0, 1e-5, 0, 0, 0, 1e-4]
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = gyro
            m.angular_velocity_covariance = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]
            m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = acc
            m.linear_acceleration_covariance = [1e-3, 0, 0, 0, 1e-3, 0, 0, 0, 1e-3]
            out.append(("imu", stamp - (n - 1 - k) * (dt // (2 * n)), m))
        if r["scan"] is not None:
            s = classes["scan"]()
            s.header.frame_id = LASER_FRAME
            P = self.world._P
            s.angle_min = float(P[FOV_MIN])
            s.angle_increment = float(P[LIDAR_STEP])
            s.angle_max = float(P[FOV_MIN] + (len(r["scan"]) - 1) * P[LIDAR_STEP])
            s.scan_time = dt / 1e9
            s.time_increment = 0.0
            # the Jackal's LiDAR (SICK LMS111): the park casts to the obstacle range and reports
            # no return (inf) beyond it
            s.range_min, s.range_max = float(self.world.robot_config.scan_min_m), LIDAR_RANGE_M
            s.ranges = r["scan"].tolist()
            out.append(("scan", stamp, s))
        if r["fix"] is not None:
            lat, lon = convert.latlon(r["fix"][0], r["fix"][1], self.graph.origin)
            f = classes["fix"]()
            f.header.frame_id = GPS_FRAME
            f.status.status = 0 if math.isfinite(lat) else -1
            f.status.service = 1
            f.latitude, f.longitude, f.altitude = lat, lon, 0.0
            var = (GPS_ACCURACY_M / 2) ** 2
            f.position_covariance = [var, 0, 0, 0, var, 0, 0, 0, 4 * var]
            f.position_covariance_type = 2
            out.append(("fix", stamp, f))
            a = classes["fix_accuracy"]()
            a.data = GPS_ACCURACY_M if math.isfinite(lat) else float("nan")
            out.append(("fix_accuracy", stamp, a))
        return out

    def _inertial(self, q: Quat, dt: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(gyro, accelerometer) of the tick: the rates from the last tick's orientation to this
        one, gravity seen at this orientation plus the wheels' forward and centripetal acceleration.
        """
        prev = self._q_prev if self._q_prev is not None else q
        self._q_prev = q
        gyro = body_rates(prev, q, dt)
        v, v_prev, w = self._motion
        acc = specific_force(q, (v - v_prev) / dt, v * w)
        return gyro, acc

    def motion_messages(
        self, il: float, ir: float, wheel: float, w_cmd: float, stamp: int, classes: dict
    ) -> list[tuple[str, int, object]]:
        """Driver feedback and odometry of :meth:`act` after the command of the tick ending ``stamp`` ns.

        They are stamped after ``stamp``, in the first half of the next tick (the feedback, then
        the odometry), so that they come after the command they answer and before the next
        tick's sensor messages, whatever the order they arrive in.
        """
        out = []
        self._motion = (float(wheel), self._motion[0], float(w_cmd))
        dt = int(round(self.world.config.dt_s * 1e9))
        Fb, Drive = classes["feedback"], classes["drive_feedback"]
        track = self.world.config.track_m
        radius = 0.098  # Jackal wheel radius (m): measured_speed in rad/s
        nf = max(int(self.repeats["feedback"]), 1)
        for k in range(nf):
            m = Fb()
            m.header.frame_id = "base_link"
            m.drivers = [
                Drive(current=il, measured_speed=(wheel - w_cmd * track / 2) / radius),
                Drive(current=ir, measured_speed=(wheel + w_cmd * track / 2) / radius),
            ]
            m.pcb_temperature, m.mcu_temperature = 35.0, 40.0
            m.commanded_mode = m.actual_mode = 1
            out.append(("feedback", stamp + (k + 1) * (dt // (4 * nf)), m))
        x, y, psi = self.pose
        no = max(int(self.repeats["odometry"]), 1)
        for k in range(no):
            o = classes["odometry"]()
            o.header.frame_id = "odom"
            o.child_frame_id = "base_link"
            o.pose.pose.position.x, o.pose.pose.position.y = x, y
            qx, qy, qz, qw = convert.yaw_quat(psi)
            o.pose.pose.orientation.x, o.pose.pose.orientation.y = qx, qy
            o.pose.pose.orientation.z, o.pose.pose.orientation.w = qz, qw
            o.twist.twist.linear.x = wheel
            o.twist.twist.angular.z = w_cmd
            out.append(("odometry", stamp + dt // 4 + (k + 1) * (dt // (4 * no)), o))
        return out

    def tf_message(self, stamp_t, tf_class, transform_class):
        """``/tf`` of the tick: ``map -> odom`` (the same frame: the odometry is the park's true
        pose) and ``odom -> base_link`` (the robot's pose, heading and tilt of the park's IMU).
        """
        x, y, psi = self.pose
        qx, qy, qz, qw = convert.yaw_quat(psi)
        return tf_class(
            transforms=[
                _transform(transform_class, stamp_t, "map", "odom", (0.0, 0.0, 0.0)),
                _transform(transform_class, stamp_t, "odom", "base_link", (x, y, 0.0), (qx, qy, qz, qw)),
            ]
        )

    @staticmethod
    def static_tf_message(stamp_t, tf_class, transform_class):
        """``/tf_static``: each sensor frame on ``base_link`` (:data:`SENSOR_FRAMES`)."""
        return tf_class(
            transforms=[
                _transform(transform_class, stamp_t, "base_link", frame, xyz) for frame, xyz in SENSOR_FRAMES.items()
            ]
        )

    def initialpose_message(self, classes: dict):
        """Where the park put the robot (its estimate and heading), as ``initialpose``."""
        from spikenav.robot.state import EX, EY

        R = self.world._R
        m = classes["initialpose"]()
        m.header.frame_id = "map"
        m.pose.pose.position.x, m.pose.pose.position.y = float(R[EX]), float(R[EY])
        o = m.pose.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in self.world.pose_quat)
        m.pose.covariance = [0.36, 0, 0, 0, 0, 0, 0, 0.36] + [0.0] * 27 + [0.01]
        return m

    # ------------------------------------------------------------------ move_base stand-in
    def command_toward(self, x: float, y: float, r: dict) -> tuple[float, float]:
        """The shared controller's command toward (x, y) from the sim's own robot (goal mode)."""
        if self.goal_robot is None:
            self.goal_robot = Robot(self.world.robot_config)
            R = self.world._R
            from spikenav.robot.state import EX, EY

            # placed like the node places itself: the estimate, facing the IMU's heading
            self.goal_robot.place(R[EX], R[EY], r["imu"][2])
        g = self.goal_robot
        dt = self.world.config.dt_s
        roll, pitch, yaw = r["imu"]
        g.imu(roll, pitch, yaw, dt=dt)
        g.scan(r["scan"])
        if r["fix"] is not None:
            g.fix(*r["fix"])
        return g.command(x, y)

    def after_act(self, il: float, ir: float, wheel: float) -> None:
        """Feed the move_base stand-in's robot the tick's currents and odometry."""
        if self.goal_robot is not None:
            self.goal_robot.currents(il, ir)
            self.goal_robot.odometry(wheel, self.world.config.dt_s)


def _transform(cls, stamp_t, parent: str, child: str, xyz, q=(0.0, 0.0, 0.0, 1.0)):
    t = cls()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp_t, parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(v) for v in xyz)
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in q)
    return t
