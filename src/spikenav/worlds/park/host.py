"""What the park world's mixins use of the world they are mixed into.

:class:`~spikenav.worlds.park.world.World` is assembled from mixins (calibration, scenario
changes, checkpointing), each in its own module. Their methods name ``self`` as a
:class:`ParkHost`, so the type checker checks every attribute they touch against what the world
declares (mypy's protocol-as-self-type idiom for mixins); nothing here runs.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Protocol

import numpy as np

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import Calibration
from spikenav.robot.legs import DriveResult
from spikenav.worlds.park.config import WorldConfig
from spikenav.worlds.park.faults import SensorFaults
from spikenav.worlds.park.terrain import Frame, Layout

#: Directed edges to drive together (a slice or ids), with the LiDAR circles and collision discs they meet.
TruthGroup = tuple[slice | np.ndarray, np.ndarray, np.ndarray]


class ParkHost(Protocol):
    """The attributes and methods of a park world that its mixins read and write."""

    name: str
    seed: int
    config: WorldConfig
    rng: np.random.Generator
    frame: Frame
    layout: Layout
    graph: WaypointGraph
    faults: SensorFaults
    robot_node: int
    _node_xy: np.ndarray
    _P: np.ndarray
    _RP: np.ndarray
    _W: np.ndarray
    _R: np.ndarray
    _peds: np.ndarray
    _surf: np.ndarray
    _circ: np.ndarray
    _coll: np.ndarray
    _closed_xy: np.ndarray
    _obstacles: list[tuple[float, float, float, bool]]
    _closed_edges: set[tuple[int, int]]
    _closed_nodes: set[int]
    _scenario_version: int
    _truth_cache: dict[int, dict[str, np.ndarray]]
    _calibration: dict[str, Calibration] | None

    def _check_node(self, node: object) -> int: ...

    def _rebuild_scenario(self) -> None: ...

    def _teleport(self, node: int, add_time: bool = True) -> None: ...

    def _ped_lateral(self) -> float: ...

    def _truth_groups(self) -> Iterable[TruthGroup]: ...

    def drive(self, nodes: Sequence[int]) -> DriveResult:
        """Drive the waypoints ``nodes`` in the world and return what happened."""
        ...

    def truth_raw(self) -> dict[str, np.ndarray]:
        """Return the expected raw measure of every directed edge, by sensor name."""
        ...
