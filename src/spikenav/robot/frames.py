"""The Jackal's coordinate frames: where each sensor sits on ``base_link`` (REP 105 names).

``map`` is the local east/north frame of the waypoints; ``odom`` coincides with it in the
simulator (its odometry is the true pose); ``base_link`` is the robot. The sensor frames are
the ``frame_id`` of the simulator's messages and of the Foxglove log's raw channels, each placed
on ``base_link`` by a static transform.
"""

from __future__ import annotations

#: Sensor frame -> (x, y, z) m from ``base_link`` (x forward, y left, z up; no rotation).
SENSOR_FRAMES = {"imu_link": (0.0, 0.0, 0.1), "front_laser": (0.12, 0.0, 0.28), "gps": (-0.1, 0.0, 0.45)}
IMU_FRAME, LASER_FRAME, GPS_FRAME = "imu_link", "front_laser", "gps"
