"""Safe import of the authors' released network pickles (Aldrich Park data).

Format (``../shared/README.md``): a plain pickled list ``[map_size, n_layers, points, cells]``,
``cells`` a list of ``[id, (lat, lon), weights, delay_buffers, visits]`` with
``weights[neighbour_id]`` = 6 floats, the delay of ``id -> neighbour_id`` per layer
(0 current, 1 obstacle, 2 GPS accuracy, 3 WiFi, 4 slope, 5 blocked).

Unpickling runs code named by the file, so :mod:`pickle` is never used: :func:`safe_load_pickle`
interprets the opcode stream itself and can build only plain data (see there). The result is
then checked against the format's schema (:func:`read_legacy_network`) with the bounds of
:mod:`spikenav.core.limits`.
"""

from __future__ import annotations

import math
import stat
from pathlib import Path

import numpy as np

from spikenav._util.deprecated import moved_names
from spikenav.core.errors import LegacyFormatError
from spikenav.core.graph import WaypointGraph, geodetic_to_enu
from spikenav.core.layers import CostLayers
from spikenav.core.limits import MAX_GRID_CELLS, MAX_GRID_SIDE, MAX_LAYERS, MAX_PICKLE_BYTES
from spikenav.formats.authors.plainpickle import safe_load_pickle
from spikenav.formats.parts import ModelParts

#: Layer order in the authors' files, mapped to our layer names (None = not used for planning).
LEGACY_LAYERS = ("current", "obstacle", "gps_accuracy", "wifi", "slope", "blocked")
#: The layers the paper plans and evaluates with: indices 0, 1, 4, 5.
LEGACY_QUERY = ("current", "obstacle", "slope", "blocked")

#: Largest integer a network pickle may hold (int64): ids, sizes and counts beyond are nonsense.
_INT_LIMIT = 2**63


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

    Examples
    --------
    >>> import pickle, tempfile, pathlib
    >>> from spikenav.formats.authors import read_legacy_network
    >>> net = [(1, 2), 1, {0: (0, 0), 1: (0, 1)},
    ...        [[0, (33.6, -117.8), {1: [2.0]}, [], 3], [1, (33.6, -117.79995), {0: [4.0]}, [], 0]]]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "net.pkl"
    >>> _ = path.write_bytes(pickle.dumps(net))
    >>> raw = read_legacy_network(path)
    >>> raw["shape"], raw["src"].tolist(), raw["dst"].tolist(), raw["weights"].tolist()
    ((1, 2), [0, 1], [1, 0], [[2.0], [4.0]])
    """
    path = Path(path)
    # Only regular files, and only of a plausible size: a FIFO or device would block the
    # read, and a network of a 17x17 grid is ~130 kB (a 200x200 one would be ~20 MB).
    try:
        st = path.stat()
    except OSError:
        st = None
    if st is None or not stat.S_ISREG(st.st_mode):
        raise LegacyFormatError(f"cannot read {path}: not a regular file (or missing)")
    size = st.st_size
    if size > MAX_PICKLE_BYTES:
        raise LegacyFormatError(f"{path} is {size} bytes; refusing network pickles over {MAX_PICKLE_BYTES} bytes")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LegacyFormatError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        obj = safe_load_pickle(data)
    except LegacyFormatError as exc:  # name the file: the pickle reader only sees bytes
        raise LegacyFormatError(f"{path}: {exc}") from None
    return parse_legacy_network(obj, path.name)


def _int(v, what: str, lo: int = -_INT_LIMIT, hi: int = _INT_LIMIT - 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise LegacyFormatError(f"{what} is {v!r}, expected an integer in [{lo}, {hi}]")
    return v


def _real(v, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise LegacyFormatError(f"{what} is {type(v).__name__} {v!r}, expected a number")
    return float(v)


def parse_legacy_network(obj, where: str = "network") -> dict:
    """Check unpickled network data against the format's schema and turn it into arrays.

    Schema (``../shared/README.md``): ``[map_size, n_layers, points, cells]``; ``map_size`` two
    integers within :data:`~spikenav.core.limits.MAX_GRID_SIDE` and
    :data:`~spikenav.core.limits.MAX_GRID_CELLS`; ``n_layers`` in 1 to :data:`~spikenav.core.limits.MAX_LAYERS`;
    ``points`` maps integer ids to integer (row, col) pairs inside the map (and pairs back to
    ids); each cell is ``[id, (lat, lon), {neighbour_id: n_layers numbers}, ...]`` with a unique
    id, finite lat/lon in degrees, a unique (row, col), and edges to other known cells.

    Raises
    ------
    LegacyFormatError
        Anything that does not fit, with the first offending item named.
    """
    rows, cols, n_layers, points, cells = _header(obj, where)
    id_to_rc = _points(points, rows, cols, where)
    by_id = _cells(cells, id_to_rc, where)
    ids = sorted(by_id)
    rowcol = np.array([id_to_rc[c] for c in ids], dtype=np.int64).reshape(-1, 2)
    if len(np.unique(rowcol[:, 0] * cols + rowcol[:, 1])) != len(ids):
        raise LegacyFormatError(f"{where}: two cells share a (row, col)")
    latlon = np.array([[by_id[c][1], by_id[c][2]] for c in ids], dtype=np.float64).reshape(-1, 2)
    src, dst, weights = _edges(by_id, ids, n_layers, where)
    visits = []
    for c in ids:
        cell = by_id[c][0]
        v = cell[4] if len(cell) > 4 else 0
        visits.append(v if isinstance(v, int) and not isinstance(v, bool) and 0 <= v < _INT_LIMIT else 0)
    return {
        "shape": (rows, cols),
        "ids": np.array(ids, dtype=np.int64),
        "rowcol": rowcol,
        "latlon": latlon,
        "src": np.array(src, dtype=np.int64),
        "dst": np.array(dst, dtype=np.int64),
        "weights": np.array(weights, dtype=np.float64).reshape(-1, n_layers),
        "visits": np.array(visits, dtype=np.int64),
    }


def _header(obj, where: str) -> tuple[int, int, int, dict, list]:
    """``(rows, cols, n_layers, points, cells)`` of ``[map_size, n_layers, points, cells]``, checked."""
    if not isinstance(obj, list) or len(obj) < 4:
        raise LegacyFormatError(f"{where}: expected [map_size, n_layers, points, cells]")
    map_size, n_layers, points, cells = obj[:4]
    if not isinstance(map_size, (list, tuple)) or len(map_size) != 2:
        raise LegacyFormatError(f"{where}: map_size is {map_size!r}, expected [rows, cols]")
    rows = _int(map_size[0], f"{where}: map rows", 1, MAX_GRID_SIDE)
    cols = _int(map_size[1], f"{where}: map cols", 1, MAX_GRID_SIDE)
    if rows * cols > MAX_GRID_CELLS:
        raise LegacyFormatError(f"{where}: a {rows}x{cols} map is over the limit of {MAX_GRID_CELLS} cells")
    n_layers = _int(n_layers, f"{where}: n_layers", 1, MAX_LAYERS)
    if not isinstance(points, dict) or not isinstance(cells, list):
        raise LegacyFormatError(f"{where}: points must be a dict and cells a list")
    if len(cells) > rows * cols:
        raise LegacyFormatError(f"{where}: {len(cells)} cells do not fit a {rows}x{cols} map")
    return rows, cols, n_layers, points, cells


def _points(points: dict, rows: int, cols: int, where: str) -> dict[int, tuple[int, int]]:
    """``id -> (row, col)`` from ``points`` (whose ``(row, col) -> id`` entries are the inverse)."""
    id_to_rc = {}
    for k, v in points.items():
        if isinstance(k, int) and not isinstance(k, bool):
            if not isinstance(v, (tuple, list)) or len(v) != 2:
                raise LegacyFormatError(f"{where}: points[{k!r}] is {v!r}, expected (row, col)")
            r = _int(v[0], f"{where}: row of point {k}", 0, rows - 1)
            c = _int(v[1], f"{where}: col of point {k}", 0, cols - 1)
            id_to_rc[k] = (r, c)
        elif not isinstance(k, tuple):
            raise LegacyFormatError(f"{where}: a points key is {type(k).__name__} {k!r}, expected an id or (row, col)")
    return id_to_rc


def _cells(cells: list, id_to_rc: dict, where: str) -> dict[int, tuple[list | tuple, float, float]]:
    """``id -> (cell, lat, lon)``, each cell's id and position checked."""
    by_id = {}
    for cell in cells:
        if not isinstance(cell, (list, tuple)) or len(cell) < 3 or not isinstance(cell[2], dict):
            raise LegacyFormatError(f"{where}: a cell is not [id, (lat, lon), weights, ...]")
        cid = _int(cell[0], f"{where}: a cell id")
        if cid not in id_to_rc:
            raise LegacyFormatError(f"{where}: cell {cid} has no (row, col) in points")
        if cid in by_id:
            raise LegacyFormatError(f"{where}: cell {cid} appears twice")
        ll = cell[1]
        if not isinstance(ll, (list, tuple)) or len(ll) != 2:
            raise LegacyFormatError(f"{where}: cell {cid} position is {ll!r}, expected (lat, lon)")
        lat, lon = _real(ll[0], f"{where}: cell {cid} latitude"), _real(ll[1], f"{where}: cell {cid} longitude")
        if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
            raise LegacyFormatError(
                f"{where}: cell {cid} position ({lat}, {lon}) is not a finite (lat, lon) in degrees"
            )
        by_id[cid] = (cell, lat, lon)
    if not by_id:
        raise LegacyFormatError(f"{where}: the network has no cells")
    return by_id


def _edges(by_id: dict, ids: list[int], n_layers: int, where: str) -> tuple[list[int], list[int], list[list[float]]]:
    """The directed edges cell by cell, as node indices (ids' order), with their layer values."""
    index = {cid: k for k, cid in enumerate(ids)}
    src, dst, weights = [], [], []
    for cid in ids:
        for nb, w in by_id[cid][0][2].items():
            nb = _int(nb, f"{where}: a neighbour id of cell {cid}")
            if nb not in index:
                raise LegacyFormatError(f"{where}: cell {cid} connects to unknown cell {nb}")
            if nb == cid:
                raise LegacyFormatError(f"{where}: cell {cid} connects to itself")
            if not isinstance(w, (list, tuple)) or len(w) != n_layers:
                raise LegacyFormatError(f"{where}: edge {cid}->{nb} does not carry {n_layers} layer values")
            w = [_real(x, f"{where}: a layer value of edge {cid}->{nb}") for x in w]
            if not all(math.isfinite(x) for x in w):
                raise LegacyFormatError(f"{where}: edge {cid}->{nb} does not carry {n_layers} finite layer values")
            src.append(index[cid])
            dst.append(index[nb])
            weights.append(w)
    return src, dst, weights


def legacy_parts(path: str | Path) -> ModelParts:
    """Read an authors' network pickle as the parts of a model (:class:`~spikenav.formats.parts.ModelParts`).

    Node ids follow the legacy ids' order (ascending), so tie-breaks that depend on ids match
    the released code. Layer values are clipped to [1, 10] (the released files stay within it).
    :func:`spikenav.import_legacy` builds the :class:`~spikenav.model.Model` from them.

    Parameters
    ----------
    path : str or Path
        A network pickle (``fixed_wgts.pkl``, ``wp_N.pkl``).

    Returns
    -------
    ModelParts
        The graph (geodetic positions, local metres about their mean), the layers named
        :data:`LEGACY_LAYERS`, and ``meta`` with the source, the legacy ids and the visit counts.

    Raises
    ------
    LegacyFormatError
        As :func:`read_legacy_network`.

    Examples
    --------
    >>> import pickle, tempfile, pathlib
    >>> from spikenav.formats.authors.legacy import legacy_parts
    >>> net = [(1, 2), 1, {0: (0, 0), 1: (0, 1)},
    ...        [[0, (33.6, -117.8), {1: [2.0]}, [], 3], [1, (33.6, -117.79995), {0: [4.0]}, [], 0]]]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "net.pkl"
    >>> _ = path.write_bytes(pickle.dumps(net))
    >>> parts = legacy_parts(path)
    >>> parts.graph.n_edges, parts.layers["current"].tolist(), parts.meta["visits"]
    (2, [2.0, 4.0], [3, 0])
    """
    raw = read_legacy_network(path)
    latlon = raw["latlon"]
    origin = (float(latlon[:, 0].mean()), float(latlon[:, 1].mean())) if len(latlon) else None
    xy = geodetic_to_enu(latlon, origin) if origin else np.zeros((0, 2))
    graph = WaypointGraph.from_edges(
        raw["rowcol"], xy, raw["src"], raw["dst"], latlon=latlon, origin=origin, shape=raw["shape"]
    )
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
    return ModelParts(graph, layers, meta)


#: Names that build a Model moved up to :mod:`spikenav.model`; the old ones warn and forward.
__getattr__ = moved_names(__name__, {"import_legacy": "spikenav.model"})
