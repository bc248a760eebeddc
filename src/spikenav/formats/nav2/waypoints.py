"""Waypoints as users name them: ``ROW,COL`` on grids and maps, a node's own id on route graphs.

A Route Server graph's nodes keep their GeoJSON ids (``properties.id``); the model orders them
by id, so node ``k`` is cell ``(0, k)``. Commands accept either form on a route graph and
report paths in the graph's ids, so a Nav2 user never needs spikenav's internal order.
"""

from __future__ import annotations

import numpy as np

from spikenav.formats.nav2.map_server import MapError


def route_graph_ids(model) -> np.ndarray | None:
    """The GeoJSON id of every node (node order), or None if ``model`` is not an imported route graph."""
    rg = model.meta.get("route_graph") if isinstance(model.meta, dict) else None
    if not isinstance(rg, dict) or not isinstance(rg.get("nodes"), list):
        return None
    try:
        ids = np.array([int(f["properties"]["id"]) for f in rg["nodes"]], np.int64)
    except (KeyError, TypeError, ValueError):
        return None
    return ids if len(ids) == model.graph.n_nodes else None


def parse_waypoint(text: str) -> tuple[int, int] | int:
    """``"R,C"`` -> ``(R, C)``; ``"ID"`` -> ``ID`` (a route graph node's id); else ValueError."""
    parts = text.replace("(", "").replace(")", "").split(",")
    if len(parts) not in (1, 2):
        raise ValueError(text)
    from spikenav.core.limits import MAX_GRID_SIDE, MAX_INT_ABS, NumberError, bounded_int

    try:  # ASCII digits only, bounded (limits.bounded_int): "٣,٤" and 26-digit rows are refused
        hi = MAX_GRID_SIDE if len(parts) == 2 else MAX_INT_ABS
        vals = tuple(bounded_int(v, "a waypoint", -hi, hi) for v in parts)
    except NumberError:
        raise ValueError(text) from None
    return vals if len(vals) == 2 else vals[0]


def resolve_waypoint(model, where, what: str = "waypoint") -> int:
    """Node index of ``where``: a ``(row, col)`` cell, or an int that is a route graph node's id.

    Raises
    ------
    MapError
        An id on a model that is not a route graph, or an id the graph does not have.
    """
    if isinstance(where, tuple):
        return model.node(where)
    ids = route_graph_ids(model)
    if ids is None:
        raise MapError(
            f"{what} {where}: this model's waypoints are ROW,COL (a single number is the node id of "
            "an imported route graph)"
        )
    k = int(np.searchsorted(ids, int(where), side="right")) - 1  # of nodes sharing an id the last, as Nav2
    if k < 0 or ids[k] != int(where):
        raise MapError(f"{what} {where}: the route graph has no node with that id")
    return k


def path_ids(model, nodes) -> list[int] | None:
    """A path's nodes in the route graph's own ids (None if ``model`` is not a route graph)."""
    ids = route_graph_ids(model)
    return None if ids is None else [int(ids[int(k)]) for k in nodes]


def path_edge_ids(model, nodes, layers=None, delay_resolution: int = 1) -> list[int] | None:
    """The route graph's own edge ids (``properties.id``) along a path: of parallel edges the one
    of least cost (so of least delay, the delays being the rounded costs: its spike arrives first), as :meth:`~spikenav.core.graph.WaypointGraph.path_edges`
    picks. None if ``model`` is not a route graph.
    """
    rg = model.meta.get("route_graph") if isinstance(model.meta, dict) else None
    if route_graph_ids(model) is None or not isinstance(rg, dict) or len(rg.get("edges", [])) != model.graph.n_edges:
        return None
    if len(nodes) < 2:
        return []
    edges = model.graph.path_edges(list(nodes), model.costmap(layers, delay_resolution).values)
    return [int(rg["edges"][int(e)]["properties"]["id"]) for e in edges]
