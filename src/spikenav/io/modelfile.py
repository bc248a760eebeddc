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
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from .atomic import write_bytes_atomic

FORMAT = "spikenav-model"
VERSION = 1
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
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "layers": list(model.layers.names),
        "shape": list(g.shape),
        "origin": list(g.origin) if g.origin is not None else None,
        "meta": model.meta,
    }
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
    """Write ``model`` to ``path`` atomically."""
    path = Path(path)
    write_bytes_atomic(path, dumps(model))
    return path


def load(path: str | Path):
    """Read a model file.

    Raises
    ------
    ModelFileError
        If the file is missing, not a spikenav model, of a newer version, or inconsistent.
    """
    from ..graph import GraphError, WaypointGraph
    from ..layers import CostLayers, LayerError
    from ..model import Model

    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"no model file at {path}")
    try:
        with np.load(path, allow_pickle=False) as npz:
            names = set(npz.files)
            arrays = {k: npz[k] for k in names if k != "meta"}
        with zipfile.ZipFile(path) as zf:
            meta = json.loads(zf.read("meta.json").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError) as exc:
        raise ModelFileError(f"{path} is not a readable spikenav model ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelFileError(f"{path} is not a spikenav model file")
    if meta.get("version") != VERSION:
        raise ModelFileError(f"{path} has model format version {meta.get('version')}; this spikenav reads version {VERSION}")
    required = {"rowcol", "xy", "indptr", "indices", "layers"}
    if not required <= set(arrays):
        raise ModelFileError(f"{path} lacks {', '.join(sorted(required - set(arrays)))}")
    try:
        graph = WaypointGraph(
            arrays["rowcol"], arrays["xy"], arrays["indptr"], arrays["indices"],
            latlon=arrays.get("latlon"), origin=tuple(meta["origin"]) if meta.get("origin") else None,
            shape=tuple(meta["shape"]),
        )
        values = arrays["layers"]
        if values.ndim != 2 or values.shape != (len(meta["layers"]), graph.n_edges):
            raise ModelFileError(f"{path}: layer array shape {values.shape} does not match the graph")
        layers = CostLayers(graph.n_edges, ())
        for name, row in zip(meta["layers"], values):
            layers.add(name, row)
    except (GraphError, LayerError, TypeError) as exc:
        raise ModelFileError(f"{path}: {exc}") from None
    return Model(graph, layers, meta=meta.get("meta") or {})
