"""Nav2 Route Server graphs (GeoJSON) <-> models (read as :class:`~spikenav.formats.parts.ModelParts`).

Reading: ``Point`` features are nodes (``properties.id``, coordinates ``[x, y]`` in metres),
``LineString``/``MultiLineString`` features are directed edges (``id``, ``startid``,
``endid``, optional ``cost`` and ``metadata``). Node ``k`` in ascending id order becomes the
model's node ``k`` at cell ``(0, k)``. Layers:

* ``cost`` (the name given by ``layer``): the edge's ``cost``, or its length in metres when it
  has none (Nav2's default distance scorer);
* one layer per key of an edge's ``metadata.layers`` (the per-layer costs export writes).

A layer's costs are kept as they are when they all lie in the model's [1, 10] (a graph that
spikenav exported), else mapped affinely onto [1, 10] (lowest -> 1, highest -> 10; all equal ->
1); the range and every original value are kept in the model's metadata, so an
unchanged edge is written back with its original numbers and a changed one in the original
units. Every property of the collection, the nodes and the edges is kept and written back,
so import -> export gives the same collection.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from spikenav.core.graph import GraphError, WaypointGraph, csr_order
from spikenav.core.layers import CostLayers, LayerError
from spikenav.formats.nav2.geojson_write import geojson_doc, write_geojson
from spikenav.formats.nav2.map_server import MapError
from spikenav.formats.nav2.route_costs import to_unit
from spikenav.formats.parts import ModelParts

# geojson_doc and write_geojson were defined here first; they stay importable from this module.
__all__ = ["GEOJSON_LIMIT_BYTES", "geojson_doc", "geojson_parts", "read_geojson", "unusual", "write_geojson"]

GEOJSON_LIMIT_BYTES = 1 << 30


def _finite(v) -> bool:
    """A finite number of bounded size (spikenav.core.limits: a 400-digit integer is not)."""
    from spikenav.core.limits import COORDINATE_RANGE, NumberError, bounded_float

    try:
        bounded_float(v, "a number", -COORDINATE_RANGE[1] * 100, COORDINATE_RANGE[1] * 100)
    except NumberError:
        return False
    return True


def _int_id(v, what: str) -> int:
    from spikenav.core.limits import MAX_INT_ABS, NumberError, bounded_int

    try:  # a signed 64-bit id: the model stores ids as int64
        return bounded_int(v, what, -MAX_INT_ABS, MAX_INT_ABS)
    except NumberError as exc:
        raise MapError(str(exc).replace("an integer", "an integer id")) from None


def read_geojson(path: str | Path) -> dict:
    """Read a GeoJSON FeatureCollection, refusing files too large to parse safely.

    Raises
    ------
    MapError
        If the file is missing, too large, not JSON, or not a FeatureCollection.
    """
    path = Path(path)
    if not path.is_file():
        raise MapError(f"no GeoJSON file at {path}")
    if path.stat().st_size > GEOJSON_LIMIT_BYTES:
        raise MapError(f"{path} is larger than {GEOJSON_LIMIT_BYTES >> 20} MB")
    _check_size_before_parsing(path)
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        raise MapError(f"{path} is not JSON ({type(exc).__name__})") from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection" or not isinstance(doc.get("features"), list):
        raise MapError(f"{path} is not a GeoJSON FeatureCollection")
    return doc


def _features(doc: dict):
    """Nodes ``(id, x, y, feature)`` and edges ``(id, start, end, cost, layers, feature)`` as
    GeoJsonGraphFileLoader takes them, with the features' positions (``("n"|"e", k)``).
    """
    nodes: list[tuple[int, float, float, dict]] = []
    edges: list[tuple[int, int, int, object, dict, dict]] = []
    where: list[tuple[str, int | dict]] = []  # ("n", node), ("e", edge) or ("x", a skipped feature)
    for k, f in enumerate(doc["features"]):
        if not isinstance(f, dict) or not isinstance(f.get("geometry"), dict):
            raise MapError(f"feature {k} has no geometry")
        gtype = f["geometry"].get("type")
        if gtype not in ("Point", "LineString", "MultiLineString"):
            where.append(("x", f))  # Nav2 skips other geometries; kept to be written back
            continue
        props = f.get("properties")
        if not isinstance(props, dict):
            raise MapError(f"feature {k} has no properties")
        fid = _int_id(props.get("id"), f"feature {k}'s properties.id")
        coords = f["geometry"].get("coordinates")
        if gtype == "Point":
            if not isinstance(coords, list) or len(coords) < 2 or not all(_finite(c) for c in coords[:2]):
                raise MapError(f"node {fid} has non-numeric coordinates {coords!r}")
            where.append(("n", len(nodes)))
            nodes.append((fid, float(coords[0]), float(coords[1]), f))
            continue
        s = _int_id(props.get("startid"), f"edge {fid}'s startid")
        e = _int_id(props.get("endid"), f"edge {fid}'s endid")
        cost = props.get("cost")
        if cost is not None and (not _finite(cost) or cost < 0):
            raise MapError(f"edge {fid}: cost must be a number >= 0, got {cost!r}")
        md = props.get("metadata")
        lay = md.get("layers") if isinstance(md, dict) else None
        if lay is not None and (not isinstance(lay, dict) or not all(_finite(v) and v >= 0 for v in lay.values())):
            raise MapError(f"edge {fid}: metadata.layers must map names to numbers >= 0")
        where.append(("e", len(edges)))
        edges.append((fid, s, e, cost, lay or {}, f))
    return nodes, edges, where


#: A graph file with more than this many non-blank bytes is refused before it is parsed: its
#: features could not fit a model's metadata (:data:`~spikenav.core.limits.MAX_JSON_BYTES`) even if
#: writing them compactly shrank them 4-fold (parsing such a file costs gigabytes and a minute).
NON_BLANK_FACTOR = 4


def _check_size_before_parsing(path: Path) -> None:
    from spikenav.core.limits import MAX_JSON_BYTES

    limit = NON_BLANK_FACTOR * MAX_JSON_BYTES
    if path.stat().st_size <= limit:
        return
    blank = np.zeros(256, np.bool_)
    blank[[0x20, 0x09, 0x0A, 0x0D]] = True
    non_blank = 0
    with open(path, "rb") as fh:
        while chunk := fh.read(16 << 20):
            non_blank += len(chunk) - int(np.count_nonzero(blank[np.frombuffer(chunk, np.uint8)]))
    if non_blank > limit:
        raise MapError(
            f"{path} holds {non_blank >> 20} MB of JSON, more than a model's metadata can hold "
            f"({MAX_JSON_BYTES >> 20} MB); split the graph"
        )


def _check_metadata_fits(path, doc: dict) -> None:
    """Refuse, before any graph is built, a graph whose model metadata could not be read back:
    the model keeps every feature to write it back, so their compact JSON is a lower bound of
    its ``meta.json`` (the model file's reader stops at :data:`~spikenav.core.limits.MAX_JSON_BYTES`).
    """
    from spikenav.core.limits import MAX_JSON_BYTES

    try:
        size = len(json.dumps(doc["features"], separators=(",", ":"), ensure_ascii=False, allow_nan=False))
    except (TypeError, ValueError, RecursionError):
        return  # not plain JSON values: the feature checks below say which
    if size > MAX_JSON_BYTES:
        raise MapError(
            f"{path}: its {len(doc['features']):,} features need over {size >> 20} MB of model metadata, "
            f"over the {MAX_JSON_BYTES >> 20} MB a model file may hold; split the graph"
        )


def unusual(node_ids, edge_ids, src, dst) -> list[str]:
    """What Nav2 accepts but a plain graph has not: repeated ids, self-loops, parallel edges."""
    notes = []
    for what, ids in (("node", node_ids), ("edge", edge_ids)):
        _, counts = np.unique(np.asarray(ids, np.int64), return_counts=True)
        if np.any(counts > 1):
            notes.append(f"{int((counts - 1).sum())} repeated {what} ids")
    loops = int(np.sum(src == dst))
    if loops:
        notes.append(f"{loops} self-loops")
    key = src[src != dst] * (max(int(src.max(initial=0)), int(dst.max(initial=0))) + 1) + dst[src != dst]
    _, counts = np.unique(key, return_counts=True)
    if np.any(counts > 1):
        notes.append(f"{int((counts - 1).sum())} parallel edges (same ends, same direction)")
    return notes


def geojson_parts(path: str | Path, layer: str = "cost") -> ModelParts:
    """Import a Route Server graph as a model's parts (see the module notes).

    Accepts what Nav2's ``GeoJsonGraphFileLoader`` accepts: node ids key the nodes (of nodes
    sharing an id, edges join the last, as the loader's id map does), every edge is added as
    given with its own id (repeated edge ids, self-loops and parallel edges are kept: a
    multigraph, each edge a synapse); features of other geometries are skipped. What was
    unusual is listed in ``meta["route_graph"]["notes"]``.

    Returns
    -------
    ModelParts
        Node ``k`` (ascending id) at cell ``(0, k)``; ``meta["route_graph"]`` keeps every feature.

    Raises
    ------
    MapError
        No nodes, non-numeric coordinates, an edge whose start or end is not a node, negative
        or non-numeric costs.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from spikenav.formats.nav2 import geojson_parts
    >>> point = lambda i, x: {"type": "Feature", "properties": {"id": i},
    ...                       "geometry": {"type": "Point", "coordinates": [x, 0.0]}}
    >>> edge = {"type": "Feature", "properties": {"id": 9, "startid": 1, "endid": 2, "cost": 30.0},
    ...         "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 0]]}}
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "graph.geojson"
    >>> _ = path.write_text(json.dumps({"type": "FeatureCollection", "features": [point(1, 0.0), point(2, 1.0), edge]}))
    >>> parts = geojson_parts(path)
    >>> parts.graph.n_edges, parts.meta["route_graph"]["ranges"]  # 30 is outside [1, 10]: rescaled, range kept
    (1, {'cost': [30.0, 30.0]})
    """
    doc = read_geojson(path)
    _check_metadata_fits(path, doc)
    nodes, edges, where = _features(doc)
    if not nodes:
        raise MapError(f"{path} has no nodes (Point features)")
    nodes, where = _nodes_by_id(nodes, where)
    src, dst = _edge_ends(nodes, edges)
    n = len(nodes)
    order = csr_order(n, src, dst)  # CSR edge k is GeoJSON edge order[k]
    csr_of = np.empty(len(order), np.int64)
    csr_of[order] = np.arange(len(order))
    # original feature order: node k -> k, CSR edge e -> -(e + 1), a skipped feature itself
    feature_order = [v if kind == "n" else (-int(csr_of[v]) - 1 if kind == "e" else v) for kind, v in where]
    notes = unusual([t[0] for t in nodes], [t[0] for t in edges], src, dst)
    multi = bool(np.any(src == dst)) or len(np.unique(src * n + dst)) < len(src)
    xy = np.array([[x, y] for _, x, y, _ in nodes], np.float64)
    try:
        g = WaypointGraph.from_edges(
            np.column_stack([np.zeros(n, np.int64), np.arange(n)]), xy, src, dst, shape=(1, n), multi=multi
        )
    except GraphError as exc:
        raise MapError(str(exc)) from None
    raw, has_cost = _raw_layers(edges, order, layer, g.edge_length_m)
    layers, ranges = _unit_layers(raw, g.n_edges)
    rg = {
        "collection": {k: v for k, v in doc.items() if k != "features"},
        "nodes": [f for (*_, f) in nodes],
        "edges": [edges[i][5] for i in order],
        "layer": layer,
        "ranges": ranges,
        "original": {k: v.tolist() for k, v in raw.items()},
        "unit_values": {k: layers[k].tolist() for k in raw},
        "had_cost": has_cost.tolist(),
        "feature_order": feature_order,
        "notes": notes,
    }
    meta = {"source": "nav2 route graph", "frame": _frame(nodes), "route_graph": rg}
    return ModelParts(g, layers, meta)


def _nodes_by_id(nodes: list, where: list) -> tuple[list, list]:
    """The nodes in ascending id order, and the feature positions renumbered to match."""
    node_order = sorted(range(len(nodes)), key=lambda k: nodes[k][0])
    rank = np.empty(len(nodes), np.int64)
    rank[node_order] = np.arange(len(nodes))
    return [nodes[k] for k in node_order], [(kind, int(rank[v])) if kind == "n" else (kind, v) for kind, v in where]


def _edge_ends(nodes: list, edges: list) -> tuple[np.ndarray, np.ndarray]:
    """Source and target node index of each edge (in the file's order)."""
    index = {}
    for k, (fid, *_rest) in enumerate(nodes):
        index[fid] = k  # the last of nodes sharing an id, as Nav2's id map keeps
    src, dst = [], []
    for fid, s, e, *_ in edges:
        for end, what in ((s, "start"), (e, "end")):
            if end not in index:
                raise MapError(f"edge {fid} joins {s} -> {e}, but its {what} {end} is not a node")
        src.append(index[s])
        dst.append(index[e])
    return np.array(src, np.int64), np.array(dst, np.int64)


def _raw_layers(edges: list, order: np.ndarray, layer: str, length: np.ndarray) -> tuple[dict, np.ndarray]:
    """Each layer's costs in the file's units, CSR order (``layer``: ``cost`` or the length), and
    which edges had a ``cost``.
    """
    raw = {layer: np.array([c if c is not None else np.nan for (_, _, _, c, _, _) in edges], np.float64)[order]}
    has_cost = ~np.isnan(raw[layer])
    raw[layer] = np.where(has_cost, raw[layer], length)
    names = sorted({k for (*_, lay, _) in edges for k in lay})
    for name in names:
        if name == layer:
            continue
        col = np.array([lay.get(name, np.nan) for (*_, lay, _) in edges], np.float64)[order]
        raw[name] = np.where(np.isnan(col), raw[layer], col)
    return raw, has_cost


def _unit_layers(raw: dict, n_edges: int) -> tuple[CostLayers, dict]:
    """The layers on the model's [1, 10] and each one's original range (None: kept as it was)."""
    layers = CostLayers(n_edges, ())
    ranges: dict[str, list[float] | None] = {}
    try:
        for name, vals in raw.items():
            lo, hi = (float(vals.min()), float(vals.max())) if len(vals) else (1.0, 1.0)
            if lo >= 1.0 and hi <= 10.0:  # already model costs (e.g. an exported learned map): kept as they are
                ranges[name] = None
                layers.add(name, vals)
            else:
                ranges[name] = [lo, hi]
                layers.add(name, to_unit(vals, lo, hi))
    except LayerError as exc:
        raise MapError(str(exc)) from None
    return layers, ranges


def _frame(nodes) -> str:
    for *_, f in nodes:
        fr = f.get("properties", {}).get("frame")
        if isinstance(fr, str):
            return fr
    return "map"
