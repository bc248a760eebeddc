"""Models -> Nav2 Route Server graphs (GeoJSON): the writing side of :mod:`spikenav.formats.nav2.geojson`.

A graph imported from GeoJSON is written back feature for feature (unchanged edges with
their original numbers, changed ones in the file's units); a native model gets ids
``0..n-1`` for its nodes and ``n..`` for its edges.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from spikenav.formats.nav2.route_costs import layer_costs


def _num(x: float):
    return int(x) if float(x).is_integer() and abs(x) < 2**53 else float(x)


def _route_graph(model) -> dict | None:
    """What an import from GeoJSON kept to write the graph back (None: a native model)."""
    rg = model.meta.get("route_graph") if isinstance(model.meta, dict) else None
    return rg if isinstance(rg, dict) else None


def _chosen_layers(model, layers) -> list[str]:
    """The layers summed into ``cost``: as given, else an imported graph's cost layer, else all."""
    rg = _route_graph(model)
    if layers is None and rg is not None and rg.get("layer") in model.layers:
        layers = [rg["layer"]]
    return list(model.layers.resolve(layers))


def geojson_doc(model, layers=None) -> dict:
    """The Route Server FeatureCollection of a model (see :func:`write_geojson`).

    Parameters
    ----------
    model : spikenav.Model
    layers : str or sequence of str, optional
        Layers summed into each edge's ``cost`` (default: an imported graph's cost layer, else
        every layer).

    Returns
    -------
    dict
        A GeoJSON ``FeatureCollection``: a ``Point`` per node, a line per directed edge.

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import geojson_doc
    >>> doc = geojson_doc(Model.grid(1, 2))
    >>> [f["geometry"]["type"] for f in doc["features"]]
    ['Point', 'Point', 'MultiLineString', 'MultiLineString']
    >>> doc["features"][2]["properties"]["startid"], doc["features"][2]["properties"]["endid"]
    (0, 1)
    """
    g = model.graph
    rg = _route_graph(model)
    chosen = _chosen_layers(model, layers)
    per = {name: layer_costs(model, name) for name in model.layers.names}
    cost = np.sum([per[name] for name in chosen], axis=0) if g.n_edges else np.zeros(0)
    if rg is not None and len(rg.get("nodes", [])) == g.n_nodes and len(rg.get("edges", [])) == g.n_edges:
        return _imported_doc(model, rg, chosen, per, cost)
    return _native_doc(model, per, cost)


def _imported_doc(model, rg: dict, chosen, per: dict, cost: np.ndarray) -> dict:
    """An imported graph's collection written back: every feature as it was read, the model's
    positions, and the costs of changed layers (in the file's units).
    """
    g = model.graph
    doc = {**rg["collection"], "features": []}
    for k, f in enumerate(rg["nodes"]):
        f = json.loads(json.dumps(f))
        c = f["geometry"]["coordinates"]
        if float(c[0]) != g.xy[k, 0] or float(c[1]) != g.xy[k, 1]:  # moved: write the model's position
            c[:2] = [float(g.xy[k, 0]), float(g.xy[k, 1])]
        doc["features"].append(f)
    single = list(chosen) == [rg["layer"]]
    unit = rg["unit_values"]
    feats_e = []
    for k, f in enumerate(rg["edges"]):
        f = json.loads(json.dumps(f))
        p = f["properties"]
        changed = {name for name in model.layers.names if name not in unit or unit[name][k] != model.layers[name][k]}
        if not single or rg["layer"] in changed:
            p["cost"] = float(cost[k])
        md = p.get("metadata") if isinstance(p.get("metadata"), dict) else None
        had = set((md or {}).get("layers", {}) or {})
        write = {
            name: float(per[name][k])
            for name in model.layers.names
            if name != rg["layer"] and (name in changed or name in had)
        }
        for name in had & set(write):
            if name not in changed and md is not None:
                write[name] = md["layers"][name]  # unchanged: the original number as it was
        if write:
            p.setdefault("metadata", {})["layers"] = write
        feats_e.append(f)
    fo = rg.get("feature_order")
    if isinstance(fo, list) and sum(not isinstance(k, dict) for k in fo) == g.n_nodes + g.n_edges:
        doc["features"] = [k if isinstance(k, dict) else doc["features"][k] if k >= 0 else feats_e[-k - 1] for k in fo]
    else:
        doc["features"] += feats_e
    return doc


def _native_doc(model, per: dict, cost: np.ndarray) -> dict:
    """A native model's collection (e.g. the learned park): ids 0..n-1 for nodes, n.. for edges."""
    g = model.graph
    n = g.n_nodes
    feats = []
    for k in range(n):
        node_meta: dict[str, float] = {"row": int(g.rowcol[k, 0]), "col": int(g.rowcol[k, 1])}
        if g.latlon is not None:
            node_meta.update(lat=float(g.latlon[k, 0]), lon=float(g.latlon[k, 1]))
        props = {
            "id": k,
            "frame": model.meta.get("frame", "map") if isinstance(model.meta, dict) else "map",
            "metadata": node_meta,
        }
        feats.append(
            {
                "type": "Feature",
                "properties": props,
                "geometry": {"type": "Point", "coordinates": [float(g.xy[k, 0]), float(g.xy[k, 1])]},
            }
        )
    src, dst = g.edge_src, g.indices
    for e in range(g.n_edges):
        a, b = int(src[e]), int(dst[e])
        feats.append(
            {
                "type": "Feature",
                "properties": {
                    "id": n + e,
                    "startid": a,
                    "endid": b,
                    "cost": _num(cost[e]),
                    "metadata": {"layers": {name: _num(per[name][e]) for name in model.layers.names}},
                },
                "geometry": {
                    "type": "MultiLineString",
                    "coordinates": [[[float(g.xy[a, 0]), float(g.xy[a, 1])], [float(g.xy[b, 0]), float(g.xy[b, 1])]]],
                },
            }
        )
    return {"type": "FeatureCollection", "name": "spikenav", "features": feats}


def write_geojson(model, out: str | Path, layers=None) -> dict:
    """Write ``model`` as a Route Server graph: edge ``cost`` = the chosen layers' sum (each in
    its own units), ``metadata.layers`` every layer's cost.

    Parameters
    ----------
    model : spikenav.Model
    out : str or Path
        The ``.geojson`` file, written atomically.
    layers : str or sequence of str, optional
        As :func:`geojson_doc`.

    Returns
    -------
    dict
        A summary: ``path``, ``nodes``, ``edges`` and the ``layers`` summed into ``cost``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import write_geojson
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "graph.geojson"
    >>> summary = write_geojson(Model.grid(2, 2), out, layers="current")
    >>> summary["nodes"], summary["edges"], summary["layers"], out.is_file()
    (4, 12, ['current'], True)
    """
    from spikenav._util.atomic import write_text_atomic

    doc = geojson_doc(model, layers)
    write_text_atomic(Path(out), json.dumps(doc, indent=1))
    return {
        "path": str(out),
        "nodes": model.graph.n_nodes,
        "edges": model.graph.n_edges,
        "layers": _chosen_layers(model, layers),
    }
