"""The spikenav model file: NPZ arrays plus JSON metadata, versioned, no pickle.

Layout (a zip archive readable by ``numpy.load(path, allow_pickle=False)``):

==================  =========================  ===========================================
member              dtype / shape              meaning
==================  =========================  ===========================================
``rowcol.npy``      int64 (n, 2)               grid (row, col) of each node
``xy.npy``          float64 (n, 2)             local east/north metres
``latlon.npy``      float64 (n, 2), optional   geodetic degrees
``indptr.npy``      int64 (n + 1,)             CSR row pointer of the directed edges
``indices.npy``     int64 (m,)                 CSR edge targets
``layers.npy``      float64 (k, m)             cost layers, order given in the metadata
``meta.json``       UTF-8 JSON                 ``{"format": "spikenav-model", "version": 1,
                                               "layers": [...], "shape": [rows, cols],
                                               "origin": [lat, lon] | null, "meta": {...}}``
==================  =========================  ===========================================

Files are written atomically and byte-for-byte deterministically (fixed zip timestamps,
fixed member order), so the same model always gives the same bytes.

Reading (:func:`load`) validates against this schema before allocating anything large: the
file must be a regular file under :data:`~spikenav.core.limits.MAX_MODEL_FILE_BYTES`; only the
members above are read (others are ignored, never decompressed; :mod:`spikenav.formats.npzread`);
each member must be stored or deflated (no encryption, deflate64 or other methods) and its size
from the zip directory within the limits; each ``.npy`` header is parsed under
:data:`~spikenav.core.limits.MAX_NPY_HEADER_BYTES` and its dtype must be a plain number type and its
declared shape must match the schema (and the member's size) before its data is read;
``meta.json`` is parsed with size and depth limits. Then the arrays are checked for
consistency: rowcol inside ``shape`` and without duplicates, finite ``xy``/``latlon``/``origin``,
a CSR ``indptr`` of ``n + 1`` non-decreasing entries ending at ``m``, targets in range, finite
layer values. Any failure is a :class:`~spikenav.core.errors.ModelFileError`.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from pathlib import Path

import numpy as np

from spikenav._util.atomic import write_bytes_atomic
from spikenav._util.text import one_line
from spikenav.core.errors import ModelFileError
from spikenav.core.graph import GraphError, WaypointGraph
from spikenav.core.layers import CostLayers, LayerError
from spikenav.core.limits import MAX_GRID_CELLS, MAX_GRID_SIDE, MAX_LAYERS, MAX_MODEL_EDGES, MAX_MODEL_NODES
from spikenav.formats.gridfile import GRID_MEMBERS, grid_from_members, write_grid
from spikenav.formats.nav2.gridmap import GridMap
from spikenav.formats.nav2.map_server import MapError
from spikenav.formats.npzread import read_npy_members
from spikenav.formats.parts import ModelParts

FORMAT = "spikenav-model"
#: Version 2 adds the grid storage (:mod:`spikenav.formats.gridfile`) and the optional ``map_cells``
#: member of edge-stored grid models; version 1 files (edges only) are read as before.
VERSION = 2
VERSIONS = (1, 2, 3)  # 3: grid files with grid_cell_planes (io/gridfile.py)
_EPOCH = (1980, 1, 1, 0, 0, 0)


def _npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


def dumps(model) -> bytes:
    """Serialise a model to the file format's bytes."""
    g = model.graph
    members = {
        "rowcol.npy": _npy_bytes(g.rowcol.astype(np.int64)),
        "xy.npy": _npy_bytes(g.xy.astype(np.float64)),
        "indptr.npy": _npy_bytes(g.indptr.astype(np.int64)),
        "indices.npy": _npy_bytes(g.indices.astype(np.int64)),
        "layers.npy": _npy_bytes(model.layers.values.astype(np.float64)),
    }
    if g.latlon is not None:
        members["latlon.npy"] = _npy_bytes(g.latlon)
    cells = getattr(model, "map_cells", None)
    if cells is not None and cells.shape == g.shape:
        members["map_cells.npy"] = _npy_bytes(cells.astype(np.int8))
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "layers": list(model.layers.names),
        "shape": list(g.shape),
        "origin": list(g.origin) if g.origin is not None else None,
        "meta": model.meta,
    }
    if getattr(g, "multi", False):
        meta["multigraph"] = True
    members["meta.json"] = json.dumps(meta, sort_keys=True, indent=1).encode("utf-8")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(members):
            info = zipfile.ZipInfo(name, date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, members[name])
    return buf.getvalue()


def save(model, path: str | Path) -> Path:
    """Write ``model`` to ``path`` atomically: as a grid (:mod:`spikenav.formats.gridfile`) when it is
    still an imported map's grid with per-cell costs, else with explicit edges.
    """
    path = Path(path)
    gm = GridMap.from_model(model)
    if gm is not None:
        return write_grid(gm, path, FORMAT, VERSION)
    write_bytes_atomic(path, dumps(model))
    return path


def save_grid(gm, path: str | Path) -> Path:
    """Write a :class:`~spikenav.formats.nav2.gridmap.GridMap` as a grid-stored model file (atomically)."""
    return write_grid(gm, Path(path), FORMAT, VERSION)


#: The members of a model file: name -> (dtype kinds accepted, number of dimensions).
MEMBERS = {
    "rowcol": ("iu", 2),
    "xy": ("fiu", 2),
    "latlon": ("fiu", 2),
    "indptr": ("iu", 1),
    "indices": ("iu", 1),
    "layers": ("fiu", 2),
    "map_cells": ("i", 2),
    **GRID_MEMBERS,
}
REQUIRED = ("rowcol", "xy", "indptr", "indices", "layers")


def _finite(path, name, a):
    if a.dtype.kind == "f" and not np.isfinite(a).all():
        raise ModelFileError(f"{path}: {name} holds NaN or infinite values")


def _pair(path, key, v, kind):
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ModelFileError(f"{path}: meta.json {key} is {v!r}, expected two {kind}s")
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or (kind == "integer" and not isinstance(x, int)):
            raise ModelFileError(f"{path}: meta.json {key} is {v!r}, expected two {kind}s")
        if isinstance(x, float) and not math.isfinite(x):
            raise ModelFileError(f"{path}: meta.json {key} is {v!r}, not finite")
    return tuple(v)


def validate_arrays(path, arrays: dict, meta: dict) -> tuple:
    """Check a model's arrays and metadata against each other; returns ``(shape, origin)``.

    Raises
    ------
    ModelFileError
        Any inconsistency (see the module notes).
    """
    layer_names = meta.get("layers")
    if not isinstance(layer_names, list) or not all(isinstance(n, str) for n in layer_names):
        raise ModelFileError(f"{path}: meta.json layers must be a list of names")
    if len(layer_names) > MAX_LAYERS:
        raise ModelFileError(f"{path}: {len(layer_names)} layers, over the limit of {MAX_LAYERS}")
    rowcol, xy, indptr, indices, values = (arrays[k] for k in REQUIRED)
    n = len(rowcol)
    if n == 0:
        raise ModelFileError(f"{path}: the waypoint graph is empty (no waypoints)")
    if "shape" not in meta:
        raise ModelFileError(f"{path}: meta.json has no shape")
    rows, cols = _pair(path, "shape", meta["shape"], "integer")
    if not (1 <= rows <= MAX_GRID_SIDE and 1 <= cols <= MAX_GRID_SIDE) or rows * cols > MAX_GRID_CELLS:
        raise ModelFileError(
            f"{path}: grid shape {rows}x{cols} is outside 1..{MAX_GRID_SIDE} per side or over {MAX_GRID_CELLS} cells"
        )
    origin = meta.get("origin")
    if origin is not None:
        origin = _pair(path, "origin", origin, "number")
        if not (-90 <= origin[0] <= 90 and -180 <= origin[1] <= 180):
            raise ModelFileError(f"{path}: origin {origin} is not a (lat, lon) in degrees")
    if not isinstance(meta.get("meta", {}), (dict, type(None))):
        raise ModelFileError(f"{path}: meta.json meta must be an object")
    if n > MAX_MODEL_NODES or n > rows * cols:
        raise ModelFileError(f"{path}: {n} waypoints do not fit a {rows}x{cols} grid (limit {MAX_MODEL_NODES})")
    if rowcol.shape[1] != 2 or xy.shape != (n, 2):
        raise ModelFileError(f"{path}: rowcol and xy must both be ({n}, 2), got {rowcol.shape} and {xy.shape}")
    rowcol = rowcol.astype(np.int64)
    if rowcol.min() < 0 or rowcol[:, 0].max() >= rows or rowcol[:, 1].max() >= cols:
        raise ModelFileError(f"{path}: a waypoint's (row, col) lies outside the {rows}x{cols} grid")
    flat = rowcol[:, 0] * cols + rowcol[:, 1]
    if len(np.unique(flat)) != n:
        raise ModelFileError(f"{path}: two waypoints share a (row, col)")
    _finite(path, "xy", xy)
    latlon = arrays.get("latlon")
    if latlon is not None:
        if latlon.shape != (n, 2):
            raise ModelFileError(f"{path}: latlon must be ({n}, 2), got {latlon.shape}")
        _finite(path, "latlon", latlon)
        if np.abs(latlon[:, 0]).max() > 90 or np.abs(latlon[:, 1]).max() > 180:
            raise ModelFileError(f"{path}: latlon holds a value outside (+-90, +-180) degrees")
    m = len(indices)
    if m > MAX_MODEL_EDGES:
        raise ModelFileError(f"{path}: {m} edges, over the limit of {MAX_MODEL_EDGES}")
    indptr = indptr.astype(np.int64)
    if len(indptr) != n + 1 or indptr[0] != 0 or indptr[-1] != m or np.any(np.diff(indptr) < 0):
        raise ModelFileError(f"{path}: indptr is not a CSR row pointer of {n + 1} entries ending at {m}")
    if m and (indices.min() < 0 or indices.max() >= n):
        raise ModelFileError(f"{path}: an edge target is outside 0..{n - 1}")
    if values.shape != (len(layer_names), m):
        raise ModelFileError(
            f"{path}: layer array shape {values.shape} does not match the graph ({len(layer_names)} layers x {m} edges)"
        )
    _finite(path, "layers", values)
    return (int(rows), int(cols)), (None if origin is None else (float(origin[0]), float(origin[1])))


def _checked_members(path: Path) -> tuple[dict, dict]:
    """The file's members under the schema's limits, and its checked ``meta.json``."""
    members = read_npy_members(path, MEMBERS, json_members=("meta.json",), required=("meta.json",))
    meta = members.pop("meta.json")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelFileError(f"{path} is not a spikenav model file")
    if meta.get("version") not in VERSIONS:
        raise ModelFileError(
            f"{path} has model format version {meta.get('version')!r}; this spikenav reads versions "
            f"{', '.join(map(str, VERSIONS))}"
        )
    return members, meta


def read_grid_members(path: str | Path):
    """The :class:`~spikenav.formats.nav2.gridmap.GridMap` of a grid-stored model file, checked as
    :func:`load` checks it, without building its waypoint graph.

    Raises
    ------
    ModelFileError
        As :func:`load`, or when the file does not store a grid.
    """
    path = Path(path)
    members, meta = _checked_members(path)
    if meta.get("storage") != "grid":
        raise ModelFileError(f"{path} does not store a grid map")
    return grid_from_members(path, members, meta)


def load(path: str | Path):
    """Read a model file, validated against the schema (see the module notes).

    Returns the parts of a model, ``(graph, layers, meta, map_cells)`` (a
    :class:`~spikenav.core.graph.WaypointGraph`, its :class:`~spikenav.core.layers.CostLayers`, the
    user metadata and the imported map's occupancy or None); :func:`spikenav.model.load` builds the :class:`~spikenav.model.Model`, so
    this format module never imports the model (data flows one way).

    Raises
    ------
    ModelFileError
        If the file is missing, not a spikenav model, of a newer version, too large for the
        limits, or inconsistent.
    """
    path = Path(path)
    members, meta = _checked_members(path)
    if meta.get("storage") == "grid":
        gm = grid_from_members(path, members, meta)
        try:
            graph, layers = gm.to_parts()
        except MapError as exc:
            raise ModelFileError(f"{path}: {one_line(exc)}") from None
        return ModelParts(graph, layers, gm.meta, gm.cells)
    missing = [k for k in REQUIRED if k not in members]
    if missing:
        raise ModelFileError(f"{path} lacks {', '.join(missing)}")
    shape, origin = validate_arrays(path, members, meta)
    try:
        graph = WaypointGraph(
            members["rowcol"],
            members["xy"].astype(np.float64),
            members["indptr"],
            members["indices"],
            latlon=None if "latlon" not in members else members["latlon"].astype(np.float64),
            origin=origin,
            shape=shape,
            multi=meta.get("multigraph") is True,
        )
        layers = CostLayers(graph.n_edges, ())
        for name, row in zip(meta["layers"], members["layers"].astype(np.float64)):
            layers.add(name, row)
    except (GraphError, LayerError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{path}: {one_line(exc)}") from None
    cells = members.get("map_cells")
    if cells is not None and (
        cells.shape != graph.shape or cells.dtype != np.int8 or (cells.size and (cells.min() < -1 or cells.max() > 100))
    ):
        raise ModelFileError(f"{path}: map_cells is not an int8 occupancy (-1..100) of the {graph.shape} grid")
    return ModelParts(graph, layers, meta.get("meta") or {}, cells)
