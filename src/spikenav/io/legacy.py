"""Safe import of the authors' released network pickles (Aldrich Park data).

Format (``../shared/README.md``): a plain pickled list ``[map_size, n_layers, points, cells]``,
``cells`` a list of ``[id, (lat, lon), weights, delay_buffers, visits]`` with
``weights[neighbour_id]`` = 6 floats, the delay of ``id -> neighbour_id`` per layer
(0 current, 1 obstacle, 2 GPS accuracy, 3 WiFi, 4 slope, 5 blocked).

Unpickling runs code named by the file, so it is never done unrestricted: the unpickler below
resolves only plain builtin container/number types and numpy's scalar and dtype
reconstructors, and refuses every other global *before* anything is built.
"""

from __future__ import annotations

import io
import math
import pickle
from pathlib import Path

import numpy as np

from ..errors import LegacyFormatError
from ..graph import WaypointGraph, geodetic_to_enu

#: Layer order in the authors' files, mapped to our layer names (None = not used for planning).
LEGACY_LAYERS = ("current", "obstacle", "gps_accuracy", "wifi", "slope", "blocked")
#: The layers the paper plans and evaluates with: indices 0, 1, 4, 5.
LEGACY_QUERY = ("current", "obstacle", "slope", "blocked")

_ALLOWED_BUILTINS = frozenset(
    {"list", "dict", "tuple", "set", "frozenset", "int", "float", "complex", "str", "bytes", "bool", "bytearray"}
)
_ALLOWED_NUMPY = frozenset(
    {
        ("numpy.core.multiarray", "scalar"),
        ("numpy._core.multiarray", "scalar"),
        ("numpy", "dtype"),
    }
)


#: Largest network pickle read (the released ones are ~130 kB).
MAX_PICKLE_BYTES = 256 << 20

def _numpy_scalar():
    try:  # numpy >= 2 keeps it in numpy._core; numpy.core is a deprecated alias there
        from numpy._core.multiarray import scalar
    except ImportError:  # numpy 1.x
        from numpy.core.multiarray import scalar
    return scalar


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        if module == "builtins" and name in _ALLOWED_BUILTINS:
            import builtins

            return getattr(builtins, name)
        if (module, name) in _ALLOWED_NUMPY:
            if name == "dtype":
                return np.dtype
            return _numpy_scalar()
        raise LegacyFormatError(f"refusing to unpickle global {module}.{name}: not a plain data type")


def safe_load_pickle(data: bytes):
    """Unpickle ``data`` allowing only builtins and numpy scalars/dtypes."""
    try:
        return _RestrictedUnpickler(io.BytesIO(data)).load()
    except LegacyFormatError:
        raise
    except Exception as exc:  # truncated or corrupt stream
        raise LegacyFormatError(f"not a readable network pickle ({type(exc).__name__}: {exc})") from None


def read_legacy_network(path: str | Path) -> dict:
    """Parse an authors' network pickle into plain arrays.

    Returns
    -------
    dict with ``shape`` (rows, cols), ``ids`` (legacy ids, ascending), ``rowcol``, ``latlon``,
    ``src``, ``dst`` (directed edges), ``weights`` (n_edges, 6), ``visits`` (per node).

    Raises
    ------
    LegacyFormatError
        On any structural problem or forbidden pickle global.
    """
    path = Path(path)
    # Only regular files, and only of a plausible size: a FIFO or device would block the
    # read, and a network of a 17x17 grid is ~130 kB (a 200x200 one would be ~20 MB).
    if not path.is_file():
        raise LegacyFormatError(f"cannot read {path}: not a regular file (or missing)")
    size = path.stat().st_size
    if size > MAX_PICKLE_BYTES:
        raise LegacyFormatError(f"{path} is {size} bytes; refusing network pickles over {MAX_PICKLE_BYTES} bytes")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LegacyFormatError(f"cannot read {path}: {exc.strerror or exc}") from None
    obj = safe_load_pickle(data)
    where = f"{path.name}"
    if not isinstance(obj, list) or len(obj) < 4:
        raise LegacyFormatError(f"{where}: expected [map_size, n_layers, points, cells]")
    map_size, n_layers, points, cells = obj[:4]
    try:
        rows, cols = (int(v) for v in map_size)
        n_layers = int(n_layers)
    except (TypeError, ValueError):
        raise LegacyFormatError(f"{where}: bad map_size or n_layers") from None
    if not isinstance(points, dict) or not isinstance(cells, list):
        raise LegacyFormatError(f"{where}: points must be a dict and cells a list")
    id_to_rc = {}
    for k, v in points.items():
        if isinstance(k, int) and isinstance(v, tuple) and len(v) == 2:
            id_to_rc[k] = (int(v[0]), int(v[1]))
    by_id = {}
    for cell in cells:
        if not isinstance(cell, (list, tuple)) or len(cell) < 3 or not isinstance(cell[2], dict):
            raise LegacyFormatError(f"{where}: a cell is not [id, (lat, lon), weights, ...]")
        cid = int(cell[0])
        if cid not in id_to_rc:
            raise LegacyFormatError(f"{where}: cell {cid} has no (row, col) in points")
        by_id[cid] = cell
    ids = sorted(by_id)
    index = {cid: k for k, cid in enumerate(ids)}
    rowcol = np.array([id_to_rc[c] for c in ids], dtype=np.int64).reshape(-1, 2)
    if len(ids) and (rowcol[:, 0].max() >= rows or rowcol[:, 1].max() >= cols or rowcol.min() < 0):
        raise LegacyFormatError(f"{where}: a waypoint lies outside the {rows}x{cols} map")
    latlon = np.array([[float(by_id[c][1][0]), float(by_id[c][1][1])] for c in ids], dtype=np.float64).reshape(-1, 2)
    src, dst, weights = [], [], []
    for cid in ids:
        for nb, w in by_id[cid][2].items():
            nb = int(nb)
            if nb not in index:
                raise LegacyFormatError(f"{where}: cell {cid} connects to unknown cell {nb}")
            w = [float(x) for x in w]
            if len(w) != n_layers or not all(math.isfinite(x) for x in w):
                raise LegacyFormatError(f"{where}: edge {cid}->{nb} does not carry {n_layers} finite layer values")
            src.append(index[cid])
            dst.append(index[nb])
            weights.append(w)
    visits = np.array([int(by_id[c][4]) if len(by_id[c]) > 4 and isinstance(by_id[c][4], int) else 0 for c in ids])
    return {
        "shape": (rows, cols),
        "ids": np.array(ids, dtype=np.int64),
        "rowcol": rowcol,
        "latlon": latlon,
        "src": np.array(src, dtype=np.int64),
        "dst": np.array(dst, dtype=np.int64),
        "weights": np.array(weights, dtype=np.float64).reshape(-1, n_layers),
        "visits": visits,
    }


def import_legacy(path: str | Path):
    """Read an authors' network pickle as a :class:`~spikenav.model.Model`.

    Node ids follow the legacy ids' order (ascending), so tie-breaks that depend on ids match
    the released code. Layer values are clipped to [1, 10] (the released files stay within it).
    """
    from ..layers import CostLayers
    from ..model import Model

    raw = read_legacy_network(path)
    latlon = raw["latlon"]
    origin = (float(latlon[:, 0].mean()), float(latlon[:, 1].mean())) if len(latlon) else None
    xy = geodetic_to_enu(latlon, origin) if origin else np.zeros((0, 2))
    graph = WaypointGraph.from_edges(raw["rowcol"], xy, raw["src"], raw["dst"], latlon=latlon, origin=origin, shape=raw["shape"])
    # Edges were given cell by cell; map each to its CSR slot.
    n = graph.n_nodes
    order = np.argsort(raw["src"] * n + raw["dst"], kind="stable")
    w = raw["weights"][order]
    n_layers = w.shape[1]
    names = list(LEGACY_LAYERS[:n_layers]) + [f"layer{k}" for k in range(len(LEGACY_LAYERS), n_layers)]
    layers = CostLayers(graph.n_edges, ())
    for k, name in enumerate(names):
        layers.add(name, np.clip(w[:, k], 1.0, 10.0))
    meta = {
        "source": f"legacy:{Path(path).name}",
        "legacy_ids": raw["ids"].tolist(),
        "visits": raw["visits"].tolist(),
    }
    return Model(graph, layers, meta=meta)
