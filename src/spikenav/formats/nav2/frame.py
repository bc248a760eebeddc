"""The map frame of a grid model: metres (origin and yaw from the map YAML) <-> cells, and route poses.

A cell ``(r, c)`` of an ``H``-row map has its centre at ``origin + R(yaw) ((c + 0.5) res, (H - r - 0.5) res)``
(row 0 at the top of the image, as map_server reads it; :func:`~spikenav.formats.nav2.gridmodel.grid_graph`).
A pose ``(x, y)`` lies in the cell whose square holds it. A route's poses are its cells' centres,
each facing the next pose (the last keeps the last step's heading), as Nav2's planners hand
their paths to a controller.
"""

from __future__ import annotations

import math

import numpy as np

from spikenav.formats.nav2.map_server import MapError


def parse_xy(text: str, what: str) -> tuple[float, float]:
    """``"X,Y"`` (metres) -> ``(x, y)``; a one-line MapError otherwise."""
    parts = text.replace("(", "").replace(")", "").split(",")
    try:
        x, y = (float(v) for v in parts)
    except ValueError:
        raise MapError(f"--{what} with --frame map is X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise MapError(f"--{what} with --frame map needs finite metres, got {text!r}")
    return x, y


def _frame(model):
    from spikenav.formats.nav2.gridmodel import map_frame

    res, origin = map_frame(model)
    return res, tuple(float(v) for v in origin), model.graph.shape[0]


def pose_cell(model, x: float, y: float) -> tuple[int, int]:
    """The ``(row, col)`` whose square holds the map-frame point ``(x, y)`` (it may be off the grid)."""
    res, (ox, oy, yaw), H = _frame(model)
    dx, dy = x - ox, y - oy
    cy, sy = math.cos(yaw), math.sin(yaw)
    u, v = cy * dx + sy * dy, -sy * dx + cy * dy
    return H - 1 - math.floor(v / res), math.floor(u / res)


def node_at_pose(model, x: float, y: float, what: str) -> int:
    """The waypoint of the map-frame point ``(x, y)``; off the map, or in a cell that is no waypoint
    (occupied, unknown or inflated-lethal), a MapError naming the nearest free pose.
    """
    g = model.graph
    r, c = pose_cell(model, x, y)
    H, W = g.shape
    if 0 <= r < H and 0 <= c < W:
        try:
            return g.node((r, c))
        except Exception:
            where = f"in cell ({r},{c}), which is occupied, unknown or inflated-lethal"
    else:
        where = f"off the map ({W}x{H} cells)"
    k = int(np.argmin(np.hypot(g.xy[:, 0] - x, g.xy[:, 1] - y)))
    nx, ny = (float(v) for v in g.xy[k])
    raise MapError(f"{what} ({x:g}, {y:g}) is {where}; the nearest free pose is {nx:.3f},{ny:.3f}")


def route_poses(model, nodes) -> list[dict]:
    """The route's poses in the map frame: ``{"x", "y", "yaw"}`` per waypoint, facing the next one."""
    xy = np.asarray(model.graph.xy[np.asarray(nodes, np.int64)], np.float64)
    if len(xy) == 1:
        return [{"x": float(xy[0, 0]), "y": float(xy[0, 1]), "yaw": 0.0}]
    step = np.diff(xy, axis=0)
    yaw = np.arctan2(step[:, 1], step[:, 0])
    yaw = np.append(yaw, yaw[-1])
    return [{"x": float(a), "y": float(b), "yaw": float(t)} for (a, b), t in zip(xy.tolist(), yaw.tolist())]
