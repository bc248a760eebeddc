"""The robot, written once for every world: waypoint controller and measurement pipeline.

Timestamped readings go in (fixes, IMU, LiDAR scans, driver currents, wheel odometry, control
ticks), per-leg readings come out (current, obstacle, slope; reached or timed out). The
simulated park calls the compiled handlers tick by tick (:mod:`spikenav.worlds.park.leg`); recorded
drives go through the same handlers from typed message streams (:mod:`spikenav.robot.streams`).
See ``docs/robot.md``.
"""

from spikenav.robot.legs import DriveResult, LegReading, summarize_legs
from spikenav.robot.params import RobotConfig, RobotConfigError
from spikenav.robot.status import LegStatus

__all__ = ["DriveResult", "LegReading", "LegStatus", "RobotConfig", "RobotConfigError", "summarize_legs"]
