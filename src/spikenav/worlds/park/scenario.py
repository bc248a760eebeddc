"""Scenario changes of a world: placed obstacles, closed legs and waypoints (the adaptation experiments)."""

from __future__ import annotations

import numpy as np

from spikenav.worlds.park.config import WorldError
from spikenav.worlds.park.host import ParkHost


class ScenarioMixin:
    """Scenario methods of :class:`~spikenav.worlds.World` (they rebuild the kernels' arrays)."""

    # ------------------------------------------------------------------ scenario changes
    def place_obstacle(self: ParkHost, at=None, *, cell=None, radius_m: float = 0.4, lidar_visible: bool = True) -> int:
        """Put an obstacle into the park (the paper's adaptation experiment).

        Parameters
        ----------
        at : int or (x, y), optional
            A waypoint id, or east/north metres.
        cell : (row, col), optional
            Grid coordinates instead (floats allowed, e.g. between two waypoints).
        radius_m : float
            Radius of the (cylindrical) obstacle.
        lidar_visible : bool
            False makes it bench-like: it blocks the robot but the LiDAR does not see it.

        Returns
        -------
        int
            Index of the placed obstacle.
        """
        if (at is None) == (cell is None):
            raise WorldError("give exactly one of a waypoint / position or cell=(row, col)")
        if not radius_m > 0:
            raise WorldError(f"obstacle radius must be positive, got {radius_m}")
        if cell is not None:
            xy = self.frame.to_xy(np.asarray(cell, dtype=np.float64))
        elif np.ndim(at) == 0:
            xy = self._node_xy[self._check_node(at)]
        else:
            xy = np.asarray(at, dtype=np.float64).reshape(2)
        self._obstacles.append((float(xy[0]), float(xy[1]), float(radius_m), bool(lidar_visible)))
        self._rebuild_scenario()
        return len(self._obstacles) - 1

    def close_edge(self: ParkHost, i: int, j: int, both: bool = True) -> None:
        """Make the leg ``i -> j`` impassable (a barrier halfway); ``both`` closes ``j -> i`` too."""
        i, j = self._check_node(i), self._check_node(j)
        self._closed_edges.add((i, j))
        if both:
            self._closed_edges.add((j, i))
        self._rebuild_scenario()

    def close_waypoint(self: ParkHost, node: int) -> None:
        """Make a waypoint unreachable: the robot cannot get within half a grid spacing of it."""
        self._closed_nodes.add(self._check_node(node))
        self._rebuild_scenario()

    def clear_scenario(self: ParkHost) -> None:
        """Remove every placed obstacle and closure."""
        self._obstacles.clear()
        self._closed_edges.clear()
        self._closed_nodes.clear()
        self._rebuild_scenario()
