"""Seeded park simulator: terrain, obstacles, a Jackal-like robot, its sensors and controller.

>>> from spikenav.world import make_world
>>> world = make_world("park", seed=0)
>>> start = world.reset()
"""

from .config import SURFACES, WorldConfig, WorldConfigError, WorldError
from .faults import COUNTERS, FAULT_KINDS, PRESETS, FaultConfigError, SensorFaults
from .world import DriveResult, WaypointVisit, World, make_world, summarize_visits

__all__ = [
    "COUNTERS",
    "FAULT_KINDS",
    "PRESETS",
    "SURFACES",
    "FaultConfigError",
    "SensorFaults",
    "DriveResult",
    "WaypointVisit",
    "World",
    "WorldConfig",
    "WorldConfigError",
    "WorldError",
    "make_world",
    "summarize_visits",
]
