"""``--world mujoco``: the park with the Jackal on the MuJoCo physics engine (``pip install spikenav[mujoco]``).

Importing this package is cheap: MuJoCo is imported only when a world is built (:func:`build`,
:func:`build_aldrich` for the Aldrich twin), and only through :mod:`.engine`. The world is
:mod:`.world`, its physics, sensors and vehicle :mod:`.physics`, :mod:`.sensors` and :mod:`.vehicle`.

>>> from spikenav.worlds import make_world
>>> world = make_world("mujoco", seed=0, rows=4, cols=4, root_zones=(), n_pedestrians=0)  # doctest: +SKIP
"""

from __future__ import annotations

__all__ = ["build", "build_aldrich"]

#: Options of the mujoco world that are not WorldConfig fields.
OPTIONS = ("lidar",)
#: Drives per directed edge for the truth (scoring only): one, not the park's two, since on
#: MuJoCo every drive costs real physics (1696 edges x ~13 s simulated each).
TRUTH_REPEATS = 1


def build(seed: int = 0, faults=None, **overrides):
    """Build the MuJoCo world (registered as ``make_world("mujoco", ...)``).

    Parameters
    ----------
    seed : int
    faults : SensorFaults, optional
        Must be none: the mujoco world injects no faults.
    **overrides
        :class:`~spikenav.worlds.WorldConfig` fields, and ``lidar=False`` to switch the scan off.

    Raises
    ------
    MujocoMissingError
        MuJoCo is not installed.
    WorldConfigError
        A bad field, a heightfield too large for memory, or faults asked for.

    Examples
    --------
    Skipped here: building MuJoCo physics and driving on it take seconds.

    >>> from spikenav.worlds.mujoco import build
    >>> world = build(seed=0, rows=3, cols=3, root_zones=(), n_pedestrians=0)  # doctest: +SKIP
    >>> world.reset(node=0), world.drive([0, 1]).end_node  # doctest: +SKIP
    (0, 1)
    """
    from spikenav.worlds.mujoco.engine import import_mujoco
    from spikenav.worlds.park.config import WorldConfig

    opts = {k: overrides.pop(k) for k in OPTIONS if k in overrides}
    overrides.setdefault("truth_repeats", TRUTH_REPEATS)
    config = WorldConfig.from_overrides(**overrides)
    import_mujoco()
    from spikenav.worlds.mujoco.world import MujocoWorld

    return MujocoWorld(config, seed=seed, name="mujoco", faults=faults, **opts)


def build_aldrich(seed: int = 0, faults=None, network=None, **overrides):
    """The Aldrich Park twin on MuJoCo (registered as ``make_world("mujoco-aldrich", ...)``).

    Raises
    ------
    TwinDataError
        The authors' data is not here (the message says how to fetch it).
    MujocoMissingError, WorldConfigError
        As :func:`build`.

    Examples
    --------
    Skipped here: it needs the authors' ``fixed_wgts.pkl`` and MuJoCo takes seconds to build it.

    >>> from spikenav.worlds.mujoco import build_aldrich
    >>> world = build_aldrich(seed=0, n_pedestrians=0)  # doctest: +SKIP
    >>> world.graph.n_nodes  # doctest: +SKIP
    243
    """
    from spikenav.worlds.aldrich.build import load_twin
    from spikenav.worlds.aldrich.world import twin_config
    from spikenav.worlds.mujoco.engine import import_mujoco
    from spikenav.worlds.park.config import WorldConfigError
    from spikenav.worlds.park.faults import SensorFaults

    if faults is not None and faults != SensorFaults():
        raise WorldConfigError("the mujoco world injects no sensor faults; run without --faults")
    opts = {k: overrides.pop(k) for k in OPTIONS if k in overrides}
    overrides.setdefault("truth_repeats", TRUTH_REPEATS)
    import_mujoco()
    spec = load_twin(network)
    from spikenav.worlds.mujoco.world import MujocoAldrichWorld

    return MujocoAldrichWorld(spec, twin_config(spec, **overrides), seed=seed, **opts)
