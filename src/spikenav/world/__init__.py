"""Seeded park simulator: terrain, obstacles, a Jackal-like robot, its sensors and controller.

>>> from spikenav.world import make_world
>>> world = make_world("park", seed=0)
>>> start = world.reset()
"""

from .config import SURFACES, WorldConfig, WorldConfigError, WorldError
from .faults import COUNTERS, FAULT_KINDS, PRESETS, FaultConfigError, SensorFaults
from .world import WORLD_BUILDERS, DriveResult, WaypointVisit, World, make_world, summarize_visits

# The Jackal on MuJoCo (imported only when built): the synthetic park and the Aldrich twin.
WORLD_BUILDERS.update({"mujoco": "spikenav.world.mujoco:build", "mujoco-aldrich": "spikenav.world.mujoco:build_aldrich"})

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
