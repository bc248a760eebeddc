"""Safe import of the authors' released network pickles (Aldrich Park data).

Format (``../shared/README.md``): a plain pickled list ``[map_size, n_layers, points, cells]``,
``cells`` a list of ``[id, (lat, lon), weights, delay_buffers, visits]`` with
``weights[neighbour_id]`` = 6 floats, the delay of ``id -> neighbour_id`` per layer
(0 current, 1 obstacle, 2 GPS accuracy, 3 WiFi, 4 slope, 5 blocked).

Unpickling runs code named by the file, so :mod:`pickle` is never used: :func:`safe_load_pickle`
interprets the opcode stream itself and can build only plain data (see there). The result is
then checked against the format's schema (:func:`read_legacy_network`) with the bounds of
:mod:`spikenav.limits`.
"""

from __future__ import annotations

import math
import pickletools
import stat
from pathlib import Path

import numpy as np

from ..errors import LegacyFormatError
from ..graph import WaypointGraph, geodetic_to_enu
from ..limits import MAX_GRID_CELLS, MAX_GRID_SIDE, MAX_LAYERS, MAX_PICKLE_ALLOC_FACTOR, MAX_PICKLE_BYTES

#: Layer order in the authors' files, mapped to our layer names (None = not used for planning).
LEGACY_LAYERS = ("current", "obstacle", "gps_accuracy", "wifi", "slope", "blocked")
#: The layers the paper plans and evaluates with: indices 0, 1, 4, 5.
LEGACY_QUERY = ("current", "obstacle", "slope", "blocked")

#: numpy's scalar reconstructor under both of its module names (numpy 1.x and 2.x pickles).
_SCALAR_GLOBALS = frozenset({("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar")})
_DTYPE_GLOBALS = frozenset({("numpy", "dtype")})
#: The only dtypes a pickle may name, built here (never from the pickle's state).
_DTYPES = {code: np.dtype(spec) for code, spec in {
    "f8": "<f8", "f4": "<f4", "i8": "<i8", "i4": "<i4", "b1": "?", "float64": "<f8", "float32": "<f4",
    "int64": "<i8", "int32": "<i4", "bool": "?"}.items()}

#: Opcodes of plain data (protocols 0-4) the interpreter below executes; every other opcode
#: (objects, persistent ids, extension registry, out-of-band buffers, bytearray) is refused.
_DATA_OPCODES = frozenset({
    "PROTO", "FRAME", "STOP", "MARK", "POP", "POP_MARK", "DUP",
    "NONE", "NEWTRUE", "NEWFALSE", "INT", "BININT", "BININT1", "BININT2", "LONG", "LONG1", "FLOAT", "BINFLOAT",
    "STRING", "BINSTRING", "SHORT_BINSTRING", "UNICODE", "BINUNICODE", "SHORT_BINUNICODE", "BINBYTES",
    "SHORT_BINBYTES", "EMPTY_LIST", "APPEND", "APPENDS", "LIST", "EMPTY_TUPLE", "TUPLE", "TUPLE1", "TUPLE2", "TUPLE3",
    "EMPTY_DICT", "DICT", "SETITEM", "SETITEMS", "PUT", "BINPUT", "LONG_BINPUT", "GET", "BINGET", "LONG_BINGET",
    "MEMOIZE", "GLOBAL", "STACK_GLOBAL", "REDUCE", "BUILD",
})
_INTS = frozenset({"INT", "BININT", "BININT1", "BININT2", "LONG", "LONG1"})
_FLOATS = frozenset({"FLOAT", "BINFLOAT"})
_LITERALS = _INTS | _FLOATS | frozenset({"STRING", "BINSTRING", "SHORT_BINSTRING", "UNICODE", "BINUNICODE",
                                         "SHORT_BINUNICODE", "BINBYTES", "SHORT_BINBYTES"})
#: Largest integer a network pickle may hold (int64): ids, sizes and counts beyond are nonsense.
_INT_LIMIT = 2**63


class _Callable:
    """A constructor the interpreter implements itself (the pickle names it, we decide what it does)."""

    def __init__(self, name: str):
        self.name = name


class _DType:
    """A dtype as the pickle names it: one of :data:`_DTYPES`, whose state may only be numpy's own."""

    def __init__(self, dtype: np.dtype):
        self.dtype = dtype
        self.state_checked = False


_SCALAR, _DTYPE = _Callable("numpy scalar"), _Callable("numpy.dtype")


class _Tainted(tuple):
    """A tuple holding a global or dtype: fine as REDUCE arguments, never as data."""


def _internal(o) -> bool:
    return isinstance(o, (_Callable, _DType, _Tainted))


def _cost(obj) -> int:
    """Bytes of Python object an opcode result takes (CPython 3.11 sizes): the allocation budget."""
    if isinstance(obj, str):
        return 49 + len(obj)
    if isinstance(obj, bytes):
        return 33 + len(obj)
    if isinstance(obj, list):
        return 88 + 8 * len(obj)
    if isinstance(obj, dict):
        return 224
    if isinstance(obj, tuple):
        return 40 + 8 * len(obj)
    return 32


def _plain_items(items) -> list:
    for o in items:
        if _internal(o):
            raise LegacyFormatError("refusing a pickle that puts a numpy global or dtype into its data")
    return items


def _reduce(func, args):
    if not isinstance(args, tuple):
        raise LegacyFormatError("REDUCE arguments are not a tuple")
    if func is _DTYPE:
        if not (1 <= len(args) <= 3) or not isinstance(args[0], str) or args[0] not in _DTYPES \
                or not all(isinstance(a, bool) for a in args[1:]):
            raise LegacyFormatError(f"refusing numpy.dtype{args!r}: only {', '.join(sorted(set(_DTYPES)))}")
        return _DType(_DTYPES[args[0]])
    if func is _SCALAR:
        if len(args) != 2 or not isinstance(args[0], _DType) or not isinstance(args[1], bytes):
            raise LegacyFormatError("refusing a numpy scalar that is not (dtype, raw bytes)")
        dtype = args[0].dtype
        if len(args[1]) != dtype.itemsize:
            raise LegacyFormatError(f"a numpy {dtype} scalar needs {dtype.itemsize} bytes, got {len(args[1])}")
        return np.frombuffer(args[1], dtype=dtype)[0].item()  # a plain Python number from validated bytes
    raise LegacyFormatError("refusing to call anything but numpy's scalar and dtype reconstructors")


def _build(obj, state):
    """BUILD is only accepted on a dtype, with exactly the state numpy itself writes for it."""
    if not isinstance(obj, _DType) or obj.state_checked:
        raise LegacyFormatError("refusing to set the state of an object (BUILD)")
    if state != obj.dtype.__reduce__()[2]:
        raise LegacyFormatError(f"refusing a numpy.dtype state {state!r} (only numpy's own for {obj.dtype})")
    obj.state_checked = True
    return obj


def safe_load_pickle(data: bytes, alloc_factor: int = MAX_PICKLE_ALLOC_FACTOR):
    """Evaluate a pickle of plain data without :mod:`pickle`: nothing in it can run or fabricate objects.

    The stream is decoded by :func:`pickletools.genops` (which only parses) and executed by a
    small stack machine here that builds lists, tuples, dicts, numbers, strings and bytes, and
    nothing else. The only globals are numpy's ``scalar`` and ``dtype``, and they are not
    called: a dtype must be one of a fixed table built here (``<f8``, ``<f4``, ``<i8``, ``<i4``,
    bool) and may only receive the exact state numpy writes for it; a scalar is rebuilt as a
    plain Python number from raw bytes of exactly that dtype's size. The objects built are
    counted against a budget of ``alloc_factor`` bytes per byte of pickle.

    Parameters
    ----------
    data : bytes
    alloc_factor : int
        Allocation budget per byte of input (:data:`~spikenav.limits.MAX_PICKLE_ALLOC_FACTOR`).

    Returns
    -------
    The unpickled plain data (numpy scalars as Python numbers).

    Raises
    ------
    LegacyFormatError
        A forbidden opcode, global or call, a malformed stream, or an exceeded budget.
    """
    budget = alloc_factor * len(data) + (1 << 16)
    stack: list = []
    marks: list = []
    memo: dict = {}
    spent = 0

    def pop_mark():
        if not marks:
            raise LegacyFormatError("malformed pickle: no MARK")
        k = marks.pop()
        items = stack[k:]
        del stack[k:]
        return items

    try:
        for op, arg, pos in pickletools.genops(data):
            name = op.name
            if name in _LITERALS:  # the bulk of a network: numbers, short strings and bytes
                if name in _INTS and not -_INT_LIMIT <= arg < _INT_LIMIT:
                    raise LegacyFormatError(f"integer at byte {pos} does not fit 64 bits")
                obj = float(arg) if name in _FLOATS else arg
                spent += _cost(obj)
                stack.append(obj)
                continue
            if name == "MEMOIZE":
                memo[len(memo)] = stack[-1]
                spent += 48
                continue
            if name == "LONG_BINGET" or name == "BINGET":
                stack.append(memo[arg])
                continue
            if name not in _DATA_OPCODES:
                raise LegacyFormatError(f"refusing pickle opcode {name} at byte {pos}: not plain data")
            if name in ("PROTO", "FRAME"):
                continue
            if name == "STOP":
                if len(stack) != 1 or marks:
                    raise LegacyFormatError("malformed pickle: STOP with a stack of the wrong size")
                return _plain_items(stack)[0]
            if name == "MARK":
                marks.append(len(stack))
                continue
            if name == "POP":
                stack.pop()
                continue
            if name == "POP_MARK":
                pop_mark()
                continue
            if name == "DUP":
                stack.append(stack[-1])
                spent += 8
                continue
            if name in ("PUT", "BINPUT", "LONG_BINPUT"):
                memo[arg] = stack[-1]
                spent += 48
                continue
            if name == "MEMOIZE":
                memo[len(memo)] = stack[-1]
                spent += 48
                continue
            if name in ("GET", "BINGET", "LONG_BINGET"):
                stack.append(memo[arg])
                continue
            if name in ("GLOBAL", "STACK_GLOBAL"):
                if name == "GLOBAL":
                    module, _, gname = arg.partition(" ")
                else:
                    gname, module = stack.pop(), stack.pop()
                    if not isinstance(module, str) or not isinstance(gname, str):
                        raise LegacyFormatError("malformed pickle: STACK_GLOBAL of non-strings")
                if (module, gname) in _SCALAR_GLOBALS:
                    stack.append(_SCALAR)
                elif (module, gname) in _DTYPE_GLOBALS:
                    stack.append(_DTYPE)
                else:
                    raise LegacyFormatError(f"refusing to unpickle global {module}.{gname}: not a plain data type")
                continue
            if name == "REDUCE":
                args = stack.pop()
                obj = _reduce(stack.pop(), args)
            elif name == "BUILD":
                state = stack.pop()
                obj = _build(stack.pop(), state)
            elif name == "NONE":
                obj = None
            elif name in ("NEWTRUE", "NEWFALSE"):
                obj = name == "NEWTRUE"
            elif name in ("INT", "BININT", "BININT1", "BININT2", "LONG", "LONG1"):
                if isinstance(arg, int) and not isinstance(arg, bool) and not -_INT_LIMIT <= arg < _INT_LIMIT:
                    raise LegacyFormatError(f"integer at byte {pos} does not fit 64 bits")
                obj = arg
            elif name in ("FLOAT", "BINFLOAT"):
                obj = float(arg)
            elif name in ("STRING", "BINSTRING", "SHORT_BINSTRING", "UNICODE", "BINUNICODE", "SHORT_BINUNICODE",
                          "BINBYTES", "SHORT_BINBYTES"):
                obj = arg
            elif name in ("EMPTY_LIST", "EMPTY_DICT", "EMPTY_TUPLE"):
                obj = {"EMPTY_LIST": list, "EMPTY_DICT": dict, "EMPTY_TUPLE": tuple}[name]()
            elif name in ("APPEND", "APPENDS"):
                items = [stack.pop()] if name == "APPEND" else pop_mark()
                if not isinstance(stack[-1], list):
                    raise LegacyFormatError("malformed pickle: APPEND to a non-list")
                stack[-1].extend(_plain_items(items))
                spent += 12 * len(items)
                continue
            elif name == "LIST":
                obj = _plain_items(pop_mark())
            elif name in ("TUPLE", "TUPLE1", "TUPLE2", "TUPLE3"):
                n = {"TUPLE1": 1, "TUPLE2": 2, "TUPLE3": 3}.get(name)
                if n is None:
                    items = pop_mark()
                else:
                    if len(stack) - (marks[-1] if marks else 0) < n:
                        raise LegacyFormatError("malformed pickle: tuple of missing items")
                    items = stack[-n:]
                    del stack[-n:]
                obj = _Tainted(items) if any(_internal(o) for o in items) else tuple(items)
            elif name in ("DICT", "SETITEM", "SETITEMS"):
                items = [stack.pop(-2), stack.pop()] if name == "SETITEM" else pop_mark()
                if len(items) % 2:
                    raise LegacyFormatError("malformed pickle: odd number of dict items")
                if name == "DICT":
                    obj = {}
                    target = obj
                else:
                    target = stack[-1]
                    if not isinstance(target, dict):
                        raise LegacyFormatError("malformed pickle: SETITEM on a non-dict")
                for k in range(0, len(_plain_items(items)), 2):
                    target[items[k]] = items[k + 1]  # unhashable keys raise TypeError below
                spent += 56 * (len(items) // 2)
                if name != "DICT":
                    if spent > budget:
                        raise LegacyFormatError(f"refusing a pickle that builds over {alloc_factor}x its size in objects")
                    continue
            else:  # pragma: no cover - every opcode of _DATA_OPCODES is handled above
                raise LegacyFormatError(f"unhandled pickle opcode {name}")
            spent += _cost(obj)
            if spent > budget:
                raise LegacyFormatError(f"refusing a pickle that builds over {alloc_factor}x its size in objects")
            stack.append(obj)
    except LegacyFormatError:
        raise
    except (ValueError, TypeError, IndexError, KeyError, EOFError, OverflowError, UnicodeDecodeError,
            AttributeError, RecursionError) as exc:  # truncated or corrupt stream
        raise LegacyFormatError(f"not a readable network pickle ({type(exc).__name__}: {one_line(exc)})") from None
    raise LegacyFormatError("not a readable network pickle (no STOP)")


def one_line(exc) -> str:
    return " ".join(str(exc).split())[:200]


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
    return parse_legacy_network(safe_load_pickle(data), path.name)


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
    integers within :data:`~spikenav.limits.MAX_GRID_SIDE` and
    :data:`~spikenav.limits.MAX_GRID_CELLS`; ``n_layers`` in 1 to :data:`~spikenav.limits.MAX_LAYERS`;
    ``points`` maps integer ids to integer (row, col) pairs inside the map (and pairs back to
    ids); each cell is ``[id, (lat, lon), {neighbour_id: n_layers numbers}, ...]`` with a unique
    id, finite lat/lon in degrees, a unique (row, col), and edges to other known cells.

    Raises
    ------
    LegacyFormatError
        Anything that does not fit, with the first offending item named.
    """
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
    id_to_rc = {}
    for k, v in points.items():
        if isinstance(k, int) and not isinstance(k, bool):  # id -> (row, col); (row, col) -> id is the inverse
            if not isinstance(v, (tuple, list)) or len(v) != 2:
                raise LegacyFormatError(f"{where}: points[{k!r}] is {v!r}, expected (row, col)")
            r = _int(v[0], f"{where}: row of point {k}", 0, rows - 1)
            c = _int(v[1], f"{where}: col of point {k}", 0, cols - 1)
            id_to_rc[k] = (r, c)
        elif not isinstance(k, tuple):
            raise LegacyFormatError(f"{where}: a points key is {type(k).__name__} {k!r}, expected an id or (row, col)")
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
            raise LegacyFormatError(f"{where}: cell {cid} position ({lat}, {lon}) is not a finite (lat, lon) in degrees")
        by_id[cid] = (cell, lat, lon)
    if not by_id:
        raise LegacyFormatError(f"{where}: the network has no cells")
    ids = sorted(by_id)
    index = {cid: k for k, cid in enumerate(ids)}
    rowcol = np.array([id_to_rc[c] for c in ids], dtype=np.int64).reshape(-1, 2)
    if len(np.unique(rowcol[:, 0] * cols + rowcol[:, 1])) != len(ids):
        raise LegacyFormatError(f"{where}: two cells share a (row, col)")
    latlon = np.array([[by_id[c][1], by_id[c][2]] for c in ids], dtype=np.float64).reshape(-1, 2)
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
