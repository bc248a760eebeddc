"""Park layout: height map, surface map and obstacle circles, built once with numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from spikenav.worlds.park.config import DIRT, GRASS, PAVED, ROOTS, WorldConfig


class Frame(Protocol):
    """Grid coordinates ``(row, col)`` <-> local east/north metres (a park's grid, or the twin's fitted one)."""

    def to_xy(self, rc: npt.ArrayLike) -> np.ndarray:
        """Return the east/north metres of grid coordinates ``rc``."""
        ...

    def to_rc(self, xy: npt.ArrayLike) -> np.ndarray:
        """Return the grid coordinates of east/north metres ``xy``."""
        ...


class GridFrame:
    """Conversion between grid coordinates ``(row, col)`` (floats) and local east/north metres.

    Matches :meth:`spikenav.core.graph.WaypointGraph.grid`: row 0 north, col 0 west, rotation
    counter-clockwise about node (0, 0).
    """

    def __init__(self, spacing_m: float, rotation_deg: float):
        self.spacing = float(spacing_m)
        th = math.radians(rotation_deg)
        self.cos, self.sin = math.cos(th), math.sin(th)

    def to_xy(self, rc: npt.ArrayLike) -> np.ndarray:
        """(..., 2) grid (row, col) -> (..., 2) east/north metres."""
        rc = np.asarray(rc, dtype=np.float64)
        e, n = rc[..., 1] * self.spacing, -rc[..., 0] * self.spacing
        return np.stack([e * self.cos - n * self.sin, e * self.sin + n * self.cos], axis=-1)

    def to_rc(self, xy: npt.ArrayLike) -> np.ndarray:
        """(..., 2) east/north metres -> (..., 2) grid (row, col)."""
        xy = np.asarray(xy, dtype=np.float64)
        e = xy[..., 0] * self.cos + xy[..., 1] * self.sin
        n = -xy[..., 0] * self.sin + xy[..., 1] * self.cos
        return np.stack([-n / self.spacing, e / self.spacing], axis=-1)


def _dist_to_polyline(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of points (n, 2) to a polyline (m, 2), same units."""
    best = np.full(len(p), np.inf)
    for a, b in zip(poly[:-1], poly[1:]):
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    return best


@dataclass
class Layout:
    """Static world arrays handed to the kernels (all float64 except ``surface``)."""

    heights: np.ndarray  # (ny, nx) metres
    surface: np.ndarray  # (ny, nx) uint8 surface ids
    tg: np.ndarray  # (x0, y0, 1/res)
    trees: np.ndarray  # (n, 3) x, y, r   LiDAR-visible, blocking
    benches: np.ndarray  # (m, 3) x, y, r  blocking only (above the LiDAR plane)
    road: np.ndarray  # (q, 2) road centre line, metres
    road_cum: np.ndarray  # (q,) arc length along it


def _raster(cfg: WorldConfig, frame: Frame) -> tuple[tuple[int, ...], np.ndarray, np.ndarray, np.ndarray]:
    """The map raster around the grid (a two-spacing margin): its shape, its points (x, y) row by row,
    their grid (row, col), and ``tg`` (x0, y0, 1 / resolution).
    """
    corners = frame.to_xy([[0, 0], [0, cfg.cols - 1], [cfg.rows - 1, 0], [cfg.rows - 1, cfg.cols - 1]])
    margin = 2.0 * cfg.spacing_m
    res = float(cfg.terrain_res_m)
    x0, y0 = corners.min(0) - margin
    x1, y1 = corners.max(0) + margin
    xs = x0 + res * np.arange(int(math.ceil((x1 - x0) / res)) + 1)
    ys = y0 + res * np.arange(int(math.ceil((y1 - y0) / res)) + 1)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    return gx.shape, pts, frame.to_rc(pts), np.array([x0, y0, 1.0 / res])


def _heights(cfg: WorldConfig, pts: np.ndarray, rc_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A hill whose top is a flat ridge (cosine flanks), plus three gentle rolls drawn from ``rng``."""
    ridge = np.asarray(cfg.hill_ridge, dtype=np.float64) * cfg.spacing_m
    d = _dist_to_polyline(rc_m, ridge)
    a, b = cfg.hill_top_halfwidth_m, cfg.hill_side_m
    prof = np.where(d <= a, 1.0, np.where(d >= a + b, 0.0, 0.5 * (1 + np.cos(np.pi * (d - a) / b))))
    h = cfg.hill_height_m * prof
    for _ in range(3):
        ang = rng.uniform(0, 2 * np.pi)
        lam = rng.uniform(25.0, 45.0)
        ph = rng.uniform(0, 2 * np.pi)
        h = h + (cfg.undulation_m / 3.0) * np.sin(2 * np.pi * (pts @ [math.cos(ang), math.sin(ang)]) / lam + ph)
    return h


def _surfaces(cfg: WorldConfig, rc: np.ndarray) -> np.ndarray:
    """Grass, a dirt path, a paved road over it, root zones on the removed cells (a surface id per point)."""
    rc_m = rc * cfg.spacing_m
    surf = np.full(len(rc), GRASS, dtype=np.uint8)
    surf[_dist_to_polyline(rc_m, np.asarray(cfg.dirt_path, float) * cfg.spacing_m) <= cfg.dirt_width_m / 2] = DIRT
    surf[_dist_to_polyline(rc_m, np.asarray(cfg.road, float) * cfg.spacing_m) <= cfg.road_width_m / 2] = PAVED
    removed = cfg.removed_cells()
    if removed:
        cells = np.asarray(removed, dtype=np.float64)
        for r, c in cells:
            inside = (np.abs(rc[:, 0] - r) <= 0.4) & (np.abs(rc[:, 1] - c) <= 0.4)
            surf[inside] = ROOTS
    return surf


def _trees(cfg: WorldConfig, frame: Frame, surface: np.ndarray, tg: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) trees: rows along segments (with jitter) plus a few scattered ones on open grass."""
    trees = []
    for (r0, c0), (r1, c1) in cfg.tree_rows:
        p0, p1 = frame.to_xy([r0, c0]), frame.to_xy([r1, c1])
        length = float(np.linalg.norm(p1 - p0))
        n = max(int(length // cfg.tree_spacing_m) + 1, 1)
        for k in range(n):
            p = p0 + (p1 - p0) * (k / max(n - 1, 1)) + rng.normal(0.0, cfg.tree_jitter_m, 2)
            trees.append((p[0], p[1], cfg.tree_radius_m))
    nodes_xy = frame.to_xy(
        np.stack(np.meshgrid(np.arange(cfg.rows), np.arange(cfg.cols), indexing="ij"), -1).reshape(-1, 2)
    )
    placed = 0
    for _ in range(200 * max(cfg.n_extra_trees, 1)):
        if placed >= cfg.n_extra_trees:
            break
        rcp = np.array([rng.uniform(0.5, cfg.rows - 1.5), rng.uniform(0.5, cfg.cols - 1.5)])
        p = frame.to_xy(rcp)
        # keep waypoints reachable and roads clear: at least 1.8 m from any waypoint, on grass
        if np.min(np.linalg.norm(nodes_xy - p, axis=1)) < 1.8:
            continue
        ij = np.round((p - tg[:2]) / float(cfg.terrain_res_m)).astype(int)
        if surface[ij[1], ij[0]] != GRASS:
            continue
        trees.append((p[0], p[1], cfg.tree_radius_m))
        placed += 1
    return np.ascontiguousarray(np.asarray(trees, dtype=np.float64).reshape(-1, 3))


def _benches(cfg: WorldConfig, frame: Frame) -> np.ndarray:
    """(m, 3) benches: a row of circles along each bench's axis (collision only)."""
    benches = []
    rr = cfg.bench_depth_m / 2
    for r, c, ang in cfg.benches:
        centre = frame.to_xy([r, c])
        t = math.radians(ang)
        axis = frame.to_xy([r + math.sin(t), c + math.cos(t)]) - centre
        axis /= np.linalg.norm(axis)
        n = max(int(math.ceil(cfg.bench_length_m / cfg.bench_depth_m)), 1)
        for k in range(n):
            off = (k - (n - 1) / 2) * (cfg.bench_length_m - 2 * rr) / max(n - 1, 1)
            p = centre + off * axis
            benches.append((p[0], p[1], rr))
    return np.ascontiguousarray(np.asarray(benches, dtype=np.float64).reshape(-1, 3))


def build_layout(cfg: WorldConfig, frame: Frame, rng: np.random.Generator) -> Layout:
    """Terrain, surfaces and obstacles of the park, drawn from ``rng`` (same rng -> same park).

    The draws come in a fixed order: the terrain's rolls, then the trees.
    """
    shape, pts, rc, tg = _raster(cfg, frame)
    heights = np.ascontiguousarray(_heights(cfg, pts, rc * cfg.spacing_m, rng).reshape(shape))
    surface = np.ascontiguousarray(_surfaces(cfg, rc).reshape(shape))
    trees = _trees(cfg, frame, surface, tg, rng)
    benches = _benches(cfg, frame)
    road = np.ascontiguousarray(frame.to_xy(np.asarray(cfg.road, dtype=np.float64)))
    road_cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(road, axis=0), axis=1))])
    return Layout(heights, surface, tg, trees, benches, road, road_cum)
