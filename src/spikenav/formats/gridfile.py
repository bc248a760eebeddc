"""The grid storage of the model file (version 2, ``"storage": "grid"``): a grid map as a grid.

A model that is still an imported map's 8-connected grid (:class:`~spikenav.formats.nav2.gridmap.GridMap`)
is stored as per-cell arrays instead of explicit edges, a few bytes per cell:

==========================  =====================  =========================================
member                      dtype / shape          meaning
==========================  =====================  =========================================
``grid_nodes.npy``          uint8 (ceil(H W / 8),) the waypoint mask, ``numpy.packbits`` of
                                                   the row-major (H, W) booleans
``grid_cells.npy``          int8 (H, W)            the map's occupancy (-1 unknown, 0..100)
``grid_cell_planes.npy``    uint8 (2, ceil(H W/8)) instead of ``grid_cells`` (version 3) when
                                                   every cell is -1, 0 or 100 (trinary maps):
                                                   ``packbits`` of the free and the occupied
                                                   cells, the rest unknown
``grid_layer_K.npy``        uint8 or float64 (H,W) layer K (``meta.json`` ``layers`` order):
                                                   levels L (cost 1 + L / 11) or costs
``meta.json``               JSON                   ``version`` 2, ``storage`` ``"grid"``,
                                                   ``shape``, ``layers``, ``grid``:
                                                   ``{"resolution", "origin": [x, y, yaw],
                                                   "derived": [...]}``
==========================  =====================  =========================================

Version 3 files differ from version 2 only by ``grid_cell_planes`` (a trinary map's 16 million
cells take 4 MB instead of 16 MB, less to checksum, write and fsync); both are read.

A layer named in ``derived`` (an import's occupancy layer) has no member: its levels are the
occupancy of ``grid_cells`` (:func:`~spikenav.formats.nav2.gridmap.derived_levels`). The members are stored uncompressed and streamed to the file (no copy of the whole file in
memory), so writing costs about what the arrays take. Reading checks every array's dtype and
shape against ``shape`` before building the graph, and refuses a grid whose waypoints would
not fit the memory available to plan (:data:`~spikenav.formats.nav2.gridmap.PLAN_BYTES_PER_NODE`).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from spikenav._util.atomic import atomic_write
from spikenav._util.numbers import is_finite_number
from spikenav.core.errors import ModelFileError
from spikenav.core.limits import MAX_LAYERS
from spikenav.formats.nav2 import map_server as nav2
from spikenav.formats.nav2.gridmap import MAX_GRID_NODES, PLAN_BYTES_PER_NODE, GridMap, cells_of_planes

_EPOCH = (1980, 1, 1, 0, 0, 0)
#: The model file version of a grid file whose cells are stored as ``grid_cell_planes``.
PLANES_VERSION = 3
#: The grid members a reader accepts: name -> (dtype kinds, ndim).
GRID_MEMBERS = {
    "grid_nodes": ("u", 1),
    "grid_cells": ("i", 2),
    "grid_cell_planes": ("u", 2),
    **{f"grid_layer_{k}": ("uf", 2) for k in range(MAX_LAYERS)},
}


def _member(zf: zipfile.ZipFile, name: str, arr: np.ndarray) -> None:
    info = zipfile.ZipInfo(name, date_time=_EPOCH)
    info.compress_type = zipfile.ZIP_STORED
    info.external_attr = 0o644 << 16
    with zf.open(info, "w", force_zip64=arr.nbytes > (1 << 30)) as fh:
        np.lib.format.write_array(fh, np.ascontiguousarray(arr), allow_pickle=False)


def cell_planes(cells: np.ndarray) -> np.ndarray | None:
    """``grid_cell_planes`` of occupancy values that are all -1, 0 or 100, else None (made block
    by block: no full-size temporaries).
    """
    flat = cells.reshape(-1)
    planes = np.empty((2, (flat.size + 7) // 8), np.uint8)
    step = 1 << 18  # pixels per block, a multiple of 8 (whole bytes of the planes)
    for a in range(0, flat.size, step):
        block = flat[a : a + step]
        free, occupied = block == 0, block == nav2.OCCUPIED
        if np.count_nonzero(free) + np.count_nonzero(occupied) + np.count_nonzero(block == nav2.UNKNOWN) != block.size:
            return None
        planes[0, a // 8 : (a + step) // 8] = np.packbits(free)
        planes[1, a // 8 : (a + step) // 8] = np.packbits(occupied)
    return planes


def _cells_of_planes(path, planes: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    n = shape[0] * shape[1]
    if planes.dtype != np.uint8 or planes.shape != (2, (n + 7) // 8):
        raise ModelFileError(f"{path}: grid_cell_planes does not match the {shape[0]}x{shape[1]} grid")
    if np.any(planes[0] & planes[1]):
        raise ModelFileError(f"{path}: grid_cell_planes marks cells both free and occupied")
    return cells_of_planes(planes, shape)


def write_grid(gm, path: str | Path, fmt: str, version: int) -> Path:
    """Write :class:`~spikenav.formats.nav2.gridmap.GridMap` ``gm`` as a model file (atomically)."""
    path = Path(path)
    with atomic_write(path) as raw:
        write_grid_to(gm, raw, fmt, version)
    return path


def write_grid_to(gm, raw, fmt: str, version: int) -> None:
    """Write ``gm`` as a model file's zip into the open binary file ``raw``."""
    names = list(gm.layers)
    derived = [name for name in names if gm.layers[name] is None]
    planes = gm.stored_planes()  # the import's own, while its cells are unchanged; else made here
    if planes is None:
        planes = cell_planes(gm.cells)
    meta = {
        "format": fmt,
        "version": version if planes is None else max(version, PLANES_VERSION),
        "storage": "grid",
        "layers": names,
        "shape": list(gm.shape),
        "origin": None,
        "grid": {"resolution": float(gm.resolution), "origin": [float(v) for v in gm.origin], "derived": derived},
        "meta": gm.meta,
    }
    members = {"grid_nodes.npy": np.packbits(gm.nodes.ravel())}
    if planes is None:
        members["grid_cells.npy"] = gm.cells.astype(np.int8, copy=False)
    else:
        members["grid_cell_planes.npy"] = planes
    for k, name in enumerate(names):
        a = gm.layers[name]
        if a is not None:
            members[f"grid_layer_{k}.npy"] = a if a.dtype == np.uint8 else np.asarray(a, np.float64)
    with zipfile.ZipFile(raw, "w") as zf:
        for name in sorted(members) + ["meta.json"]:
            if name == "meta.json":
                info = zipfile.ZipInfo(name, date_time=_EPOCH)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, json.dumps(meta, sort_keys=True, indent=1).encode("utf-8"))
            else:
                _member(zf, name, members[name])


def grid_from_members(path, members: dict, meta: dict):
    """The :class:`~spikenav.formats.nav2.gridmap.GridMap` of a grid-stored file's checked members.

    Raises
    ------
    ModelFileError
        Missing or inconsistent members, or more waypoints than fit the memory available.
    """
    names, (H, W), res, origin, derived = _grid_meta(path, meta)
    stored = [k for k, name in enumerate(names) if name not in derived]
    cells_key = "grid_cell_planes" if "grid_cell_planes" in members else "grid_cells"
    for key in ["grid_nodes", cells_key] + [f"grid_layer_{k}" for k in stored]:
        if key not in members:
            raise ModelFileError(f"{path} lacks {key}.npy")
    nodes, cells = _nodes_and_cells(path, members, cells_key, (H, W))
    layers: dict[str, np.ndarray | None] = {}
    for k, name in enumerate(names):
        layers[name] = None if name in derived else _grid_layer(path, k, members[f"grid_layer_{k}"], (H, W))
    user = meta.get("meta") or {}
    if not isinstance(user, dict):
        raise ModelFileError(f"{path}: meta.json meta must be an object")
    return GridMap(nodes, cells, layers, float(res), tuple(float(v) for v in origin), user)


def _grid_meta(path, meta: dict) -> tuple[list[str], tuple[int, int], float, list, list]:
    """``meta.json``'s layer names, shape, resolution, origin and derived layers, checked."""
    names = meta.get("layers")
    if (
        not isinstance(names, list)
        or not all(isinstance(n, str) for n in names)
        or len(names) > MAX_LAYERS
        or len(set(names)) != len(names)
    ):
        raise ModelFileError(f"{path}: meta.json layers must be a list of distinct names")
    shape, grid = meta.get("shape"), meta.get("grid")
    if not (
        isinstance(shape, list)
        and len(shape) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in shape)
    ):
        raise ModelFileError(f"{path}: meta.json shape must be [rows, cols], got {shape!r}")
    H, W = shape
    if H * W > MAX_GRID_NODES:
        raise ModelFileError(f"{path}: a {H}x{W} grid is over the {MAX_GRID_NODES:,} cells a grid model may have")
    res = grid.get("resolution") if isinstance(grid, dict) else None
    origin = grid.get("origin") if isinstance(grid, dict) else None
    if not (
        isinstance(grid, dict)
        and isinstance(res, (int, float))
        and is_finite_number(res)
        and res > 0
        and isinstance(origin, list)
        and len(origin) == 3
        and all(map(is_finite_number, origin))
    ):
        raise ModelFileError(f"{path}: meta.json grid needs a positive resolution and an origin [x, y, yaw]")
    derived = grid.get("derived", [])
    if not isinstance(derived, list) or not set(derived) <= set(names):
        raise ModelFileError(f"{path}: meta.json grid.derived must list some of the layers")
    return names, (H, W), float(res), origin, derived


def _nodes_and_cells(path, members: dict, cells_key: str, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The waypoint mask and the occupancy, checked against the grid and the memory to plan on."""
    H, W = shape
    packed, cells = members["grid_nodes"], members[cells_key]
    if cells_key == "grid_cell_planes":
        cells = _cells_of_planes(path, cells, (H, W))
    if (
        packed.dtype != np.uint8
        or packed.shape != ((H * W + 7) // 8,)
        or cells.dtype != np.int8
        or cells.shape != (H, W)
    ):
        raise ModelFileError(f"{path}: grid_nodes and grid_cells do not match the {H}x{W} grid")
    if cells.size and (cells.min() < -1 or cells.max() > 100):
        raise ModelFileError(f"{path}: grid_cells holds values outside -1..100")
    nodes = np.unpackbits(packed, count=H * W).view(bool).reshape(H, W)
    n = int(np.count_nonzero(nodes))
    if n == 0:
        raise ModelFileError(f"{path}: the waypoint graph is empty (no waypoints)")
    avail = nav2.available_memory()
    if avail is not None and n * PLAN_BYTES_PER_NODE > avail:
        raise ModelFileError(
            f"{path}: its {n:,} waypoints need about {n * PLAN_BYTES_PER_NODE / 1e9:.1f} GB to plan "
            f"on, more than the {avail / 1e9:.1f} GB available (at most "
            f"{avail // PLAN_BYTES_PER_NODE:,} waypoints fit)"
        )
    return nodes, cells


def _grid_layer(path, k: int, a: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Stored layer ``k``: levels (uint8, at most 99) or finite costs (float64) of the grid's shape."""
    if a.shape != shape or a.dtype not in (np.uint8, np.float64):
        raise ModelFileError(f"{path}: grid_layer_{k} is {a.dtype} {a.shape}, expected uint8 or float64 {shape}")
    if a.dtype == np.uint8 and a.size and a.max() > 99:
        raise ModelFileError(f"{path}: grid_layer_{k} holds levels over 99")
    if a.dtype == np.float64 and not np.isfinite(a).all():
        raise ModelFileError(f"{path}: grid_layer_{k} holds NaN or infinite values")
    return a
