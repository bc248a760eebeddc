"""Occupancy maps <-> 8-connected grid models, and a model's per-cell cost as a scale-mode map.

One node per traversable cell, row and column as in the image (row 0 at the top), ``xy`` the
cell centre in the map frame (metres, ``origin`` and ``yaw`` applied). Every pair of
8-neighbouring nodes is joined both ways; an edge's cost is the cost of the cell it enters
(as the SWP's delays are the cost of entering a waypoint, and as pyastar2d's weights are).

Occupancy ``v`` (0 free .. 99) costs ``1 + v / 11`` (1 .. 10); occupied cells (100) are not
nodes; unknown cells are removed (``unknown="blocked"``) or free (cost 1). The export writes
cost ``c`` as ``v = round(11 * (c - 1))`` in a scale-mode PGM whose thresholds make ``v``
exact (pixel ``255 - v``, ``free_thresh = 0``, ``occupied_thresh = 100 / 255``), so a model
imported from a map writes the same cells and costs back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spikenav.formats.nav2 import map_server as nav2
from spikenav.formats.nav2.gridmap import (  # noqa: F401
    COST_MODES,
    MAX_GRID_NODES,
    PLAN_BYTES_PER_NODE,
    GridMap,
    derived_levels,
    grid_graph,
    grid_xy,
    level_cost,
)
from spikenav.formats.nav2.map_server import (
    OCCUPIED,
    MapError,
    MapInfo,
    classify,
    classify_planes,
    read_map,
    read_pixels,
    read_yaml,
)
from spikenav.formats.parts import ModelParts

#: Occupancy 0..99 -> cost 1..10.
COST_PER_LEVEL = 1.0 / 11.0
#: Thresholds of an exported scale-mode map: pixel ``255 - v`` reads back as occupancy ``v``.
EXPORT_FREE_THRESH = 0.0
EXPORT_OCCUPIED_THRESH = 100.0 / 255.0
UNKNOWN_CHOICES = ("blocked", "free")
MASK_KINDS = ("cost", "keepout", "speed")


def occupancy_cost(v: np.ndarray) -> np.ndarray:
    """Cost 1..10 of occupancy values 0..99 (unknown and occupied are handled by the caller)."""
    return 1.0 + np.clip(np.asarray(v, np.float64), 0, 99) / 11.0


def cost_level(c: np.ndarray) -> np.ndarray:
    """The occupancy level 0..99 a cost 1..10 is written as (nearest level)."""
    return np.clip(np.rint((np.asarray(c, np.float64) - 1.0) * 11.0), 0, 99).astype(np.int64)


def parse_mask(spec: str, kind: str) -> tuple[str, Path, str]:
    """Split a ``NAME=FILE.yaml`` mask option into ``(name, path, kind)``.

    Raises
    ------
    MapError
        If ``spec`` lacks a name or a file.
    """
    name, sep, path = spec.partition("=")
    if not sep or not name.strip() or not path.strip():
        raise MapError(f"a mask is NAME=FILE.yaml, got {spec!r}")
    return name.strip(), Path(path.strip()), kind


def downsample_blocks(keep: np.ndarray, costs: list[np.ndarray], k: int):
    """``k`` x ``k`` pixel blocks as cells: a block is traversable only if every pixel of it is,
    and costs the most any of its pixels costs (a robot may cross any part of it).

    Blocks are aligned on the map's lower-left corner (the YAML ``origin``), so the map frame
    stays exact: missing pixels of the top rows and right columns are padding that neither
    blocks a cell nor adds cost. Returns ``(keep, costs)`` of shape ``(ceil(H/k), ceil(W/k))``.
    """
    H, W = keep.shape
    top, right = (-H) % k, (-W) % k
    kp = np.pad(keep, ((top, 0), (0, right)), constant_values=True)
    Hb, Wb = kp.shape[0] // k, kp.shape[1] // k
    out_keep = kp.reshape(Hb, k, Wb, k).all(axis=(1, 3))
    out_costs = [
        np.pad(c, ((top, 0), (0, right)), constant_values=_lowest(c.dtype)).reshape(Hb, k, Wb, k).max(axis=(1, 3))
        for c in costs
    ]
    return out_keep, out_costs


def _lowest(dtype):
    return np.iinfo(dtype).min if np.issubdtype(dtype, np.integer) else -np.inf


def check_nodes(n: int, k: int = 1) -> None:
    """Refuse, before any graph is built, a map whose model would not fit the memory available
    to plan on it (:data:`PLAN_BYTES_PER_NODE`); the message gives the --downsample that fits.
    """
    avail = nav2.available_memory()
    fits = MAX_GRID_NODES if avail is None else min(MAX_GRID_NODES, avail // PLAN_BYTES_PER_NODE)
    if n > fits:
        need = 1
        while need * need * fits < n:
            need += 1
        why = (
            f"the {MAX_GRID_NODES:,} waypoints a grid model may have"
            if avail is None or fits == MAX_GRID_NODES
            else f"the {fits:,} waypoints whose model fits the {avail / 1e9:.1f} GB of memory available "
            f"(about {PLAN_BYTES_PER_NODE} bytes each to plan)"
        )
        raise MapError(
            f"the map has {n:,} traversable cells{'' if k == 1 else f' at --downsample {k}'}, over {why}; "
            f"give --downsample {need} or more (blocks of K x K pixels as cells)"
        )


def _mask_layer(m, kind: str):
    """A mask's cells as a layer: levels (uint8) for cost and keepout masks, float costs for speed."""
    mv = m.cells
    if kind == "speed":
        pct = np.where(mv > 0, mv, 0).astype(np.float64)
        return np.where(pct > 0, np.minimum(10.0, 100.0 / np.maximum(pct, 1e-9)), 1.0)
    return np.where(mv == OCCUPIED, 99, np.clip(mv, 0, 99)).astype(np.uint8)  # occupied: cost 10


# map_parts and spikenav.model.model_from_map repeat these parameters (see map_parts).
def grid_from_map(
    path: str | Path,
    unknown: str = "blocked",
    layer: str = "occupancy",
    masks=(),
    downsample: int = 1,
    costs: str = "metric",
    inflation=None,
):
    """Import a map_server map as a :class:`~spikenav.formats.nav2.gridmap.GridMap` (no graph built).

    Parameters
    ----------
    path : map YAML.
    unknown : ``"blocked"`` (unknown cells are not nodes) or ``"free"`` (cost 1).
    layer : name of the occupancy cost layer.
    masks : iterable of ``(name, yaml_path, kind)``, kind ``"cost"`` (occupancy as a cost
        layer, occupied = 10), ``"keepout"`` (occupied cells are removed, the rest as ``"cost"``)
        or ``"speed"`` (a speed-limit percent ``s`` costs ``min(10, 100 / s)``, 0 = no limit).
    downsample : int
        Plan on blocks of ``downsample`` x ``downsample`` pixels (:func:`downsample_blocks`); the
        model's resolution is the map's times this.
    costs : ``"metric"`` (default: a move costs its length in metres times the cell cost,
        :mod:`spikenav.formats.nav2.metric`) or ``"cell"`` (the cost of the cell entered).
    inflation : :class:`~spikenav.formats.nav2.inflation.Inflation` or None
        Nav2's inflation layer around occupied cells (lethal cells are not nodes).

    Raises
    ------
    MapError
        Bad map or mask, masks of another size, no traversable cell, or more traversable cells
        than fit the memory (the message gives the ``downsample`` that fits).
    """
    if unknown not in UNKNOWN_CHOICES:
        raise MapError(f"--unknown is free or blocked, got {unknown!r}")
    k = int(downsample)
    if isinstance(downsample, bool) or k != downsample or k < 1:
        raise MapError(f"--downsample is a whole number of pixels >= 1, got {downsample!r}")
    info = read_yaml(path)
    px, unknown_free = read_pixels(info.image), unknown == "free"
    if masks or inflation is not None or k > 1:  # they read the cells
        (cells, keep), planes = classify(px, info, unknown_free), None
    else:  # a plain import: a trinary map's cells are only stored, as bit planes made from the pixels
        cells, keep, planes = classify_planes(px, info, unknown_free)
    del px
    image_shape = keep.shape
    info.cells = cells
    layers: dict = {layer: None}  # None: the occupancy levels, derived from the cells when needed
    keep, mask_meta = _apply_masks(masks, cells, keep, layers)
    if inflation is not None:  # on the image's pixels, before any --downsample
        keep, inflated = inflation.apply(cells == OCCUPIED, keep, level_cost(derived_levels(cells)), info.resolution)
        layers[layer] = inflated  # float costs: the occupancy levels raised by the inflation
    if k > 1:
        keep, blocks = downsample_blocks(keep, [derived_levels(cells) if a is None else a for a in layers.values()], k)
        layers = dict(zip(layers, blocks))
        cells, planes = np.where(keep, 0, OCCUPIED).astype(np.int8), None  # a block is free or not
    n = int(np.count_nonzero(keep))
    if n == 0:
        raise MapError("the map has no free cell: nothing to plan on")
    check_nodes(n, k)
    resolution = float(f"{info.resolution * k:.12g}")  # 0.05 x 3 is 0.15 in the YAML, not 0.15000000000000002
    meta = {
        "source": "nav2 map",
        "frame": "map",
        **_cost_meta(costs, inflation),
        "map": {
            **info.to_meta(image_shape),
            "resolution": resolution,
            "downsample": k,
            "image_resolution": info.resolution,
            "unknown": unknown,
            "layer": layer,
            "masks": mask_meta,
            "cost": "1 + occupancy / 11 of the cell entered; occupied cells are not nodes",
        },
    }
    return GridMap(keep, cells, layers, resolution, info.origin, meta, planes)


def _apply_masks(masks, cells: np.ndarray, keep: np.ndarray, layers: dict) -> tuple[np.ndarray, dict]:
    """Each mask as a layer (added to ``layers``); keepout masks remove their occupied cells from
    ``keep``. Returns the new ``keep`` and each mask's metadata.
    """
    mask_meta = {}
    for name, mpath, kind in masks:
        if kind not in MASK_KINDS:
            raise MapError(f"unknown mask kind {kind!r}")
        m = read_map(mpath)
        assert m.cells is not None  # read_map always reads the cells (MapInfo.cells is None only for a YAML alone)
        if m.cells.shape != cells.shape:
            raise MapError(
                f"mask {name} is {m.cells.shape[1]}x{m.cells.shape[0]}, the map {cells.shape[1]}x{cells.shape[0]}"
            )
        layers[name] = _mask_layer(m, kind)
        if kind == "keepout":
            keep = keep & (m.cells != OCCUPIED)
        mask_meta[name] = {"kind": kind, **m.to_meta()}
    return keep, mask_meta


# Written out, not shared: map_parts and spikenav.model.model_from_map take grid_from_map's
# parameters one by one, so each public signature documents itself (help(), the CLI docs).
def map_parts(
    path: str | Path,
    unknown: str = "blocked",
    layer: str = "occupancy",
    masks=(),
    downsample: int = 1,
    costs: str = "metric",
    inflation=None,
) -> ModelParts:
    r"""Import a map_server map as a grid model's parts (see :func:`grid_from_map`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.formats.nav2 import map_parts
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "map.pgm").write_bytes(b"P5 3 2 255 " + bytes([254, 254, 254, 254, 0, 254]))
    >>> _ = (d / "map.yaml").write_text("image: map.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n"
    ...                                 "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    >>> parts = map_parts(d / "map.yaml")
    >>> parts.graph.n_nodes, parts.map_cells.shape
    (5, (2, 3))
    """
    return grid_parts(grid_from_map(path, unknown, layer, masks, downsample, costs, inflation))


def grid_parts(gm: GridMap) -> ModelParts:
    """The parts of a grid map's model: waypoint graph, per-edge layers, metadata and map cells."""
    g, layers = gm.to_parts()
    return ModelParts(g, layers, gm.meta, gm.cells)


def _cost_meta(costs: str, inflation) -> dict:
    if costs not in COST_MODES:
        raise MapError(f"--costs is metric or cell, got {costs!r}")
    return {"costs": costs, **({"inflation": inflation.to_meta()} if inflation is not None else {})}


def map_frame(model) -> tuple[float, tuple[float, float, float]]:
    """``(resolution, origin)`` of the map a model is drawn on: the imported map's, else the
    grid spacing and the lower-left corner of the cells (unrotated models).

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import map_frame
    >>> map_frame(Model.grid(2, 3, spacing_m=0.5))  # node (0, 0) at (0, 0): the corner half a cell off
    (0.5, (-0.25, -0.75, 0.0))
    """
    m = model.meta.get("map") if isinstance(model.meta, dict) else None
    if isinstance(m, dict) and "resolution" in m and "origin" in m:
        ox, oy, yaw = (float(v) for v in m["origin"])
        return float(m["resolution"]), (ox, oy, yaw)
    g = model.graph
    rc, xy = g.rowcol, g.xy
    card = np.abs(rc[g.indices] - rc[g.edge_src]).sum(axis=1) == 1
    if not card.any():
        raise MapError("the model has no grid steps: its spacing (the map's resolution) is unknown")
    res = float(np.median(g.edge_length_m[card]))
    H = g.shape[0]
    # cell centre = origin + ((c + 0.5) res, (H - r - 0.5) res): solve for the origin at node 0
    ox = float(xy[0, 0] - (rc[0, 1] + 0.5) * res)
    oy = float(xy[0, 1] - (H - rc[0, 0] - 0.5) * res)
    return res, (ox, oy, 0.0)


def cell_costs(model, layers=None) -> tuple[np.ndarray, bool]:
    """Per-cell cost (H, W) of entering each cell (NaN: no node), and whether every cell's
    in-edges agree (if not, the mean is written).

    One chosen layer: its values; several: the query's combination (sum, rescaled to [1, 10]).

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import cell_costs
    >>> cost, exact = cell_costs(Model.grid(2, 3, removed=[(0, 2)]), "current")
    >>> cost.tolist(), exact
    ([[1.0, 1.0, nan], [1.0, 1.0, 1.0]], True)
    """
    g = model.graph
    chosen = model.layers.resolve(layers)
    vals = model.layers[chosen[0]] if len(chosen) == 1 else model.costmap(chosen).values
    n = g.n_nodes
    cnt = np.bincount(g.indices, minlength=n)
    tot = np.bincount(g.indices, weights=vals, minlength=n)
    mean = np.where(cnt > 0, tot / np.maximum(cnt, 1), 1.0)
    exact = bool(np.all(np.abs(vals - mean[g.indices]) <= 1e-12 * np.maximum(1.0, np.abs(vals))))
    H, W = g.shape
    out = np.full((H, W), np.nan)
    out[g.rowcol[:, 0], g.rowcol[:, 1]] = mean
    return out, exact


def map_image(model, layers=None) -> np.ndarray:
    """The (H, W) uint8 scale-mode image of a model: 255 - level of each cell's cost, 0 = no node.

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import map_image
    >>> map_image(Model.grid(2, 3, removed=[(0, 2)]), "current").tolist()  # cost 1: white; no node: black
    [[255, 255, 0], [255, 255, 255]]
    """
    cost, _ = cell_costs(model, layers)
    img = np.zeros(cost.shape, np.uint8)
    ok = np.isfinite(cost)
    img[ok] = (255 - cost_level(cost[ok])).astype(np.uint8)
    return img


def info_of(model) -> MapInfo | None:
    """The :class:`MapInfo` fields an imported model remembers (no cells), or None."""
    m = model.meta.get("map") if isinstance(model.meta, dict) else None
    if not isinstance(m, dict):
        return None
    return MapInfo(
        Path(m["yaml"]),
        Path(m["image"]),
        float(m["resolution"]),
        tuple(m["origin"]),
        int(m["negate"]),
        float(m["occupied_thresh"]),
        float(m["free_thresh"]),
        m["mode"],
    )
