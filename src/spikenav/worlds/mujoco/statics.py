"""The park's static obstacles as MuJoCo geoms, and the terrain grid's size, worked out before MuJoCo runs.

Trees (and visible placed obstacles) become tall cylinders the LiDAR sees; benches, hidden
obstacles, closed legs' barriers and closed waypoints become low boxes it does not.
"""

from __future__ import annotations

import math

import numpy as np

from spikenav.core.limits import MAX_HFIELD_CELLS
from spikenav.worlds.mujoco.sensors import heights_at
from spikenav.worlds.park.config import WorldConfig, WorldConfigError

#: Height of benches, barriers and hidden obstacles: under the 0.38 m scan plane, above the
#: 0.25 m chassis top, so the robot pushes against them unseen.
LOW_BOX_HEIGHT_M = 0.28


def hfield_shape_for(config: WorldConfig) -> tuple[int, int]:
    """(rows, cols) of the terrain grid the park's layout builds for ``config``, computed before it exists.

    Raises
    ------
    WorldConfigError
        More than :data:`spikenav.core.limits.MAX_HFIELD_CELLS` samples.
    """
    from spikenav.worlds.park.terrain import GridFrame

    frame = GridFrame(config.spacing_m, config.rotation_deg)
    corners = frame.to_xy([[0, 0], [0, config.cols - 1], [config.rows - 1, 0], [config.rows - 1, config.cols - 1]])
    margin = 2.0 * config.spacing_m
    lo, hi = corners.min(0) - margin, corners.max(0) + margin
    res = float(config.terrain_res_m)
    nx = int(math.ceil((hi[0] - lo[0]) / res)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / res)) + 1
    if nx * ny > MAX_HFIELD_CELLS:
        raise WorldConfigError(
            f"a {ny} x {nx} heightfield ({ny * nx:,} samples, {ny * nx * 40 / 2**30:.1f} GiB with MuJoCo's copies) "
            f"is more than the {MAX_HFIELD_CELLS:,} this machine's memory allows; use a coarser terrain_res_m or a smaller grid"
        )
    return ny, nx


def _low_boxes(config: WorldConfig, frame, layout, obstacles, closed_edges, closed_nodes, node_xy) -> np.ndarray:
    """(m, 5) boxes ``x, y, half length, half width, yaw``: benches, hidden obstacles, barriers."""
    box_list: list[tuple[float, ...]] = []
    if not config.benches:  # benches given only as circles (the twin's): square low boxes
        for x, y, rad in np.asarray(layout.benches, float).reshape(-1, 3):
            box_list.append((x, y, rad, rad, 0.0))
    for r, cc, ang in config.benches:
        centre = frame.to_xy([r, cc])
        t = math.radians(ang)
        axis = frame.to_xy([r + math.sin(t), cc + math.cos(t)]) - centre
        box_list.append(
            (*centre, 0.5 * config.bench_length_m, 0.5 * config.bench_depth_m, math.atan2(axis[1], axis[0]))
        )
    for x, y, rad, vis in obstacles:
        if not vis:
            box_list.append((x, y, rad, rad, 0.0))
    for a, b in closed_edges:
        if a < b or (b, a) not in closed_edges:
            pa, pb = node_xy[a], node_xy[b]
            mid = 0.5 * (pa + pb)
            yaw = math.atan2(pb[1] - pa[1], pb[0] - pa[0]) + math.pi / 2
            box_list.append((*mid, 0.3 * config.spacing_m, 0.1, yaw))
    for n in closed_nodes:
        half = 0.5 * config.spacing_m - config.robot_radius_m
        box_list.append((*node_xy[n], half, half, 0.0))
    return np.asarray(box_list, float).reshape(-1, 5)


def static_geoms(
    config: WorldConfig, frame, layout, obstacles=(), closed_edges=(), closed_nodes=(), node_xy=None
) -> tuple[np.ndarray, np.ndarray]:
    """The scene's trees and boxes, standing on the layout's terrain, as :func:`.vehicle.scene_xml` takes them.

    Parameters
    ----------
    config, frame, layout
        The park world's configuration, grid frame and layout.
    obstacles, closed_edges, closed_nodes, node_xy
        The scenario: placed obstacles ``(x, y, r, visible)``, closed legs, closed waypoints.

    Returns
    -------
    trees : (n, 4) array
        ``x, y, z_ground, radius``: the layout's trees and the visible placed obstacles.
    boxes : (m, 8) array
        ``x, y, z_ground, half_length, half_depth, height, yaw, visible_flag``.
    """
    H, tg = layout.heights, layout.tg

    def z(xy):
        return heights_at(H, tg, xy)

    tree_list = [(x, y, r) for x, y, r in layout.trees] + [(x, y, r) for x, y, r, v in obstacles if v]
    trees = np.asarray(tree_list, float).reshape(-1, 3)
    boxes = _low_boxes(config, frame, layout, obstacles, closed_edges, closed_nodes, node_xy)
    tree_rows = np.column_stack([trees[:, :2], z(trees[:, :2]) if len(trees) else np.zeros(0), trees[:, 2]])
    box_rows = np.column_stack(
        [
            boxes[:, :2],
            z(boxes[:, :2]) if len(boxes) else np.zeros(0),
            boxes[:, 2:4],
            np.full(len(boxes), LOW_BOX_HEIGHT_M),
            boxes[:, 4],
            np.zeros(len(boxes)),
        ]
    )
    return tree_rows, box_rows


def footprints(tree_rows: np.ndarray, box_rows: np.ndarray) -> np.ndarray:
    """(k, 3) footprints ``x, y, bounding radius`` of the static obstacles, to put the robot down beside them.

    Parameters
    ----------
    tree_rows, box_rows : array
        As :func:`static_geoms` gives them.
    """
    return np.vstack(
        [
            tree_rows[:, [0, 1, 3]].reshape(-1, 3),
            np.column_stack([box_rows[:, :2], np.hypot(box_rows[:, 3], box_rows[:, 4])]).reshape(-1, 3),
        ]
    )


def clear_of(footprints: np.ndarray, x: float, y: float, reach: float) -> tuple[float, float]:
    """The nearest spot to (x, y) where a footprint of radius ``reach`` overlaps none of ``footprints``.

    As a person carrying the robot would put it down beside a bench that stands on a waypoint.

    Parameters
    ----------
    footprints : (k, 3) array
        As :func:`footprints` gives them.
    x, y : float
        Where the robot was meant to stand.
    reach : float
        The robot's bounding radius with a margin.
    """
    for _ in range(20):
        moved = False
        for cx, cy, r in footprints:
            dx, dy = x - cx, y - cy
            dist = math.hypot(dx, dy)
            if dist < r + reach:
                if dist < 1e-9:
                    dx, dy, dist = 1.0, 0.0, 1.0
                x, y = cx + dx / dist * (r + reach), cy + dy / dist * (r + reach)
                moved = True
        if not moved:
            break
    return x, y
