"""The synthetic park: the kinematic simulator the agent trains in.

:class:`World` (built by :func:`spikenav.worlds.make_world`) is assembled from the config
(:mod:`.config`), the terrain (:mod:`.terrain`), sensor faults (:mod:`.faults`), the LiDAR
(:mod:`.lidar`) and the compiled leg kernels: one leg (:mod:`.leg`), each tick's world halves
before and after the robot's command (:mod:`.sense`, :mod:`.act`). :class:`StreamRecorder`
records a drive as the robot's message streams.
"""

from spikenav.worlds.park.config import WorldConfig
from spikenav.worlds.park.faults import SensorFaults
from spikenav.worlds.park.recorder import StreamRecorder
from spikenav.worlds.park.world import World

__all__ = ["SensorFaults", "StreamRecorder", "World", "WorldConfig"]
