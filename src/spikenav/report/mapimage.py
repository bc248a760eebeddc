"""Imported maps drawn as their users know them: a Nav2 map as its image, a route graph by ids.

* :func:`imported_kind` - ``"map"`` (from ``import-map``), ``"route graph"`` (``import-graph``)
  or None (a learned or synthetic model);
* :func:`draw_map_image` - the map image in the map frame (metres; ``origin`` and ``yaw``
  applied), each cell grey by its cost of entry (white = cost 1, darker = costlier, as the
  scale-mode PGM ``export-map`` writes), cells that are not waypoints black;
* :func:`label_nodes` - a route graph's own node ids beside its nodes (small graphs).

On imported models no edge is "never driven": every cost came from the map, so the grey of
learned maps is not used.
"""

from __future__ import annotations

import numpy as np

#: Colour of cells that are not waypoints (occupied, unknown-as-blocked, or masked out).
NOT_A_WAYPOINT = "black"
#: Node ids are written beside the nodes of route graphs up to this many nodes.
MAX_LABELLED_NODES = 60


def imported_kind(model) -> str | None:
    """What an imported model came from: ``"map"``, ``"route graph"`` or None."""
    meta = model.meta if isinstance(model.meta, dict) else {}
    if isinstance(meta.get("map"), dict):
        return "map"
    if isinstance(meta.get("route_graph"), dict):
        return "route graph"
    return None


def draw_map_image(ax, model, layers=None, colorbar: bool = True):
    """Draw ``model``'s map image on ``ax`` in the map frame; returns the image artist.

    Parameters
    ----------
    model : Model
        A grid model with a map frame (:func:`spikenav.formats.nav2.map_frame`).
    layers : str or list, optional
        The layers whose cost of entry shades each cell (one raw layer, or the query's combination).
    """
    import matplotlib.pyplot as plt
    from matplotlib.transforms import Affine2D

    from spikenav.formats.nav2.gridmodel import cell_costs, map_frame

    res, (ox, oy, yaw) = map_frame(model)
    cost, _ = cell_costs(model, layers)
    H, W = cost.shape
    cmap = plt.get_cmap("gray_r").copy()
    cmap.set_bad(NOT_A_WAYPOINT)
    # white (cost 1) .. 80 % grey (cost 10): the darkest cost stays apart from the black non-waypoints
    im = ax.imshow(
        np.ma.masked_invalid(cost),
        cmap=cmap,
        vmin=1.0,
        vmax=1.0 + 9.0 / 0.8,
        origin="upper",
        extent=(0.0, W * res, 0.0, H * res),
        interpolation="nearest",
        zorder=0,
    )
    im.set_transform(Affine2D().rotate(yaw).translate(ox, oy) + ax.transData)
    corners = np.array([[0, 0], [W * res, 0], [0, H * res], [W * res, H * res]], float)
    c, s = np.cos(yaw), np.sin(yaw)
    xy = corners @ np.array([[c, s], [-s, c]]) + (ox, oy)
    pad = 0.02 * float(np.ptp(xy, axis=0).max())  # start and goal markers on the border stay whole
    ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map frame)")
    ax.set_ylabel("y (m, map frame)")
    if colorbar:
        cb = ax.figure.colorbar(im, ax=ax, shrink=0.85, pad=0.02)
        cb.set_label("cost of entering the cell (black: not a waypoint)")
        cb.ax.set_ylim(1.0, 10.0)
    return im


def label_nodes(ax, model) -> int:
    """Write a small route graph's own node ids beside its nodes; returns how many were written."""
    from spikenav.formats.nav2.waypoints import route_graph_ids

    ids = route_graph_ids(model)
    if ids is None or len(ids) > MAX_LABELLED_NODES:
        return 0
    for (x, y), i in zip(np.asarray(model.graph.xy, float), ids):
        ax.annotate(str(int(i)), (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8, zorder=6)
    return len(ids)
