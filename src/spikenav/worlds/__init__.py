"""Seeded worlds for the robot: the simulated park (terrain, obstacles, sensors) and its registry.

A world owns one random generator, so one seed gives one run. :func:`make_world` builds a
registered world by name: ``park`` (the synthetic park, :mod:`.park`), ``aldrich`` (the twin of
the authors' Aldrich Park, :mod:`.aldrich`), ``mujoco`` and ``mujoco-aldrich`` (the Jackal on
MuJoCo, :mod:`.mujoco`). The ROS 1 and ROS 2 worlds live with :mod:`spikenav.ros`.

>>> from spikenav.worlds import make_world
>>> world = make_world("park", seed=0)
>>> start = world.reset()

New worlds register a factory in :data:`WORLDS` (see ``docs/robot.md``).
"""

from spikenav.robot.legs import DriveResult, LegReading, summarize_legs  # noqa: F401  (old import path, see __all__)
from spikenav.worlds.park.config import SURFACES, WorldConfig, WorldConfigError, WorldError
from spikenav.worlds.park.faults import COUNTERS, FAULT_KINDS, PRESETS, FaultConfigError, SensorFaults
from spikenav.worlds.park.world import WaypointVisit, World  # noqa: F401  (old import path, see __all__)

#: The per-path totals (kept under the simulator's old name).
summarize_visits = summarize_legs


def _park(seed: int, faults, **overrides) -> World:
    return World(WorldConfig.from_overrides(**overrides), seed=seed, name="park", faults=faults)


#: Registered world names -> factories ``(seed, faults, **overrides) -> world``. A world
#: provides what :class:`spikenav.learning.agent.Agent` uses: ``graph``, ``robot_node``, ``drive(nodes)
#: -> DriveResult``, ``calibrate``, ``truth``, ``reset``, ``sim_time_s``, ``state_dict`` /
#: ``load_state_dict`` (docs/robot.md).
WORLDS = {"park": _park}


def _aldrich(seed: int, faults, **overrides):
    from spikenav.worlds.aldrich.build import make_aldrich  # the twin of Aldrich Park (needs the authors' data)

    return make_aldrich(seed=seed, faults=faults, **overrides)


WORLDS["aldrich"] = _aldrich


def _mujoco(seed: int, faults, **overrides):
    from spikenav.worlds.mujoco import build  # the Jackal on MuJoCo (imported only when a world is built)

    return build(seed=seed, faults=faults, **overrides)


def _mujoco_aldrich(seed: int, faults, **overrides):
    from spikenav.worlds.mujoco import build_aldrich  # the twin on MuJoCo

    return build_aldrich(seed=seed, faults=faults, **overrides)


WORLDS.update({"mujoco": _mujoco, "mujoco-aldrich": _mujoco_aldrich})


def make_world(name: str = "park", seed: int = 0, faults: SensorFaults | None = None, **overrides):
    """Build a named world.

    Parameters
    ----------
    name : str
        A key of :data:`WORLDS` (``"park"``: the authors' Aldrich Park-like grid).
    seed : int
        Seed of the world's single generator.
    faults : SensorFaults, optional
        Sensor faults to inject (default none).
    **overrides
        World settings to change (park: :class:`WorldConfig` fields, e.g. ``n_pedestrians=0``).

    Returns
    -------
    World

    Raises
    ------
    WorldConfigError
        Unknown world, unknown field or a bad value.

    Examples
    --------
    A 4 x 4 park without people; the robot starts on a waypoint and drives one leg:

    >>> from spikenav.worlds import make_world
    >>> world = make_world("park", seed=0, rows=4, cols=4, root_zones=(), n_pedestrians=0)
    >>> world.graph.n_nodes
    16
    >>> start = world.reset(node=0)
    >>> world.drive([0, 1]).end_node
    1
    """
    if name not in WORLDS:
        raise WorldConfigError(f"unknown world {name!r}; known: {', '.join(sorted(WORLDS))}")
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise WorldConfigError(f"seed must be an integer, got {seed!r}") from None
    return WORLDS[name](seed, faults, **overrides)


# DriveResult, LegReading (WaypointVisit) and summarize_visits (summarize_legs) stay importable
# from here under their old names, but are spikenav.robot's API, documented and exported there.
__all__ = [
    "COUNTERS",
    "FAULT_KINDS",
    "PRESETS",
    "SURFACES",
    "WORLDS",
    "FaultConfigError",
    "SensorFaults",
    "World",
    "WorldConfig",
    "WorldConfigError",
    "WorldError",
    "make_world",
]
