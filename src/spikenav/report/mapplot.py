"""Drawing a waypoint map on a matplotlib axes: the building block of every map figure.

Coordinates come from the model (``graph.xy``: metres east and north of the map's origin;
GPS maps are converted with pymap3d), never from a grid assumption, and edges are drawn with
one :class:`~matplotlib.collections.LineCollection`, so maps with 10^4+ edges draw quickly.

Each directed edge ``i -> j`` is drawn as the half segment from the midpoint of ``i-j`` to
``j``: the two halves of a segment show the two directions, and the half touching a waypoint
is the cost of driving into it (the delays E-prop learns). Edges never driven (every layer
still at the initial cost) are grey. A metre scale bar is drawn in the lower left.

Functions
---------
draw_map        edges coloured by a per-edge value, waypoints, removed cells, scale bar
draw_paths      paths with start (white circle) and goal (gold star) markers
never_driven    mask of edges whose layers all still hold the initial cost
scale_bar       a metre scale bar on map axes
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D

#: Colour of edges never driven (initial cost) and of removed cells.
GREY = "0.78"
#: Default sequential colour map of costs.
COST_CMAP = "viridis"


def positions(graph) -> np.ndarray:
    """(n, 2) plot coordinates in metres (east, north)."""
    return np.asarray(graph.xy, dtype=float)


def half_segments(graph, pos: np.ndarray | None = None) -> np.ndarray:
    """(m, 2, 2) segments midpoint -> target, one per directed edge (edge id order)."""
    pos = positions(graph) if pos is None else pos
    a, b = pos[graph.edge_src], pos[graph.indices]
    return np.stack([(a + b) / 2.0, b], axis=1)


def never_driven(layers, initial: float = 1.0) -> np.ndarray:
    """Edges whose every layer still holds ``initial`` (no measurement ever moved them)."""
    vals = np.asarray(layers.values, dtype=float)
    return np.all(vals == initial, axis=0)


def typical_spacing(graph) -> float:
    """A short typical edge length (m): the scale of markers and line widths."""
    if graph.n_edges == 0:
        return 1.0
    s = float(np.quantile(graph.edge_length_m, 0.25))
    return s if s > 0 else 1.0


def _nice(x: float) -> float:
    p = 10.0 ** np.floor(np.log10(max(x, 1e-9)))
    return max([k * p for k in (1, 2, 5, 10) if k * p <= x] or [p])


def scale_bar(ax, length_m: float | None = None, loc: str = "lower left") -> None:
    """A metre scale bar (about a fifth of the map's width unless ``length_m`` is given)."""
    from mpl_toolkits.axes_grid1.anchored_artists import (
        AnchoredSizeBar,
    )

    x0, x1 = ax.get_xlim()
    length = length_m or _nice(abs(x1 - x0) / 5.0)
    label = f"{length:g} m"
    bar = AnchoredSizeBar(
        ax.transData,
        length,
        label,
        loc,
        pad=0.4,
        borderpad=0.3,
        sep=3,
        frameon=True,
        size_vertical=0,
        fontproperties={"size": 9},
    )
    bar.patch.set_alpha(0.8)
    bar.patch.set_edgecolor("none")
    ax.add_artist(bar)


def removed_positions(graph) -> np.ndarray:
    """Plot positions (x, y in metres) of grid cells without a waypoint, for grid-like graphs.

    Positions come from the least-squares affine map (row, col) -> (x, y) of the existing
    waypoints; when that map does not fit them (within a tenth of the median edge length),
    the graph is not a grid and nothing is returned.
    """
    rows, cols = graph.shape
    n = graph.n_nodes
    if n < 3 or rows * cols == n or rows * cols > 4_000_000:
        return np.zeros((0, 2))
    A = np.column_stack([graph.rowcol.astype(float), np.ones(n)])
    coef, *_ = np.linalg.lstsq(A, graph.xy, rcond=None)
    resid = np.abs(A @ coef - graph.xy).max()
    scale = float(np.median(graph.edge_length_m)) if graph.n_edges else 1.0
    if resid > 0.1 * scale:
        return np.zeros((0, 2))
    rr, cc = np.nonzero(graph.node_at < 0)
    return np.column_stack([rr, cc, np.ones(len(rr))]) @ coef


removed_cells = removed_positions


def draw_map(
    ax,
    graph,
    values: np.ndarray | None = None,
    *,
    cmap: str = COST_CMAP,
    vmin: float | None = None,
    vmax: float | None = None,
    grey: np.ndarray | None = None,
    label: str = "edge cost",
    colorbar: bool = True,
    node_size: float | None = None,
    show_removed: bool = True,
    bar: bool = True,
    lw: float | None = None,
):
    """Draw the map on ``ax``; returns the edge :class:`LineCollection` (the colour-bar mappable).

    Parameters
    ----------
    graph : WaypointGraph
    values : (m,) per-edge values, optional
        Colour of each directed edge; None draws every edge light grey.
    grey : (m,) bool, optional
        Edges drawn grey whatever their value (e.g. :func:`never_driven`).
    label : str
        Colour-bar label.
    """
    pos = positions(graph)
    seg = half_segments(graph, pos)
    n_e = len(seg)
    width = lw if lw is not None else (1.6 if n_e < 5000 else 0.8)
    order = np.arange(n_e)
    if values is None:
        lc = LineCollection(seg, colors=GREY, linewidths=width, zorder=1)  # type: ignore[arg-type]  # (m, 2, 2) array: documented, not in the stubs
        ax.add_collection(lc)
    else:
        values = np.asarray(values, dtype=float)
        grey = np.zeros(n_e, bool) if grey is None else np.asarray(grey, bool)
        shown = order[~grey]
        vmin = float(np.nanmin(values[shown])) if vmin is None and shown.size else vmin
        vmax = float(np.nanmax(values[shown])) if vmax is None and shown.size else vmax
        if grey.any():
            ax.add_collection(LineCollection(seg[grey], colors=GREY, linewidths=width, zorder=1))
        lc = LineCollection(seg[shown], cmap=cmap, linewidths=width, zorder=1.5)
        lc.set_array(values[shown])
        lc.set_clim(vmin, vmax)
        ax.add_collection(lc)
        if colorbar:
            cb = ax.figure.colorbar(lc, ax=ax, shrink=0.85, pad=0.02)
            cb.set_label(label)
    if show_removed:
        rm = removed_cells(graph)
        if len(rm):
            ax.scatter(rm[:, 0], rm[:, 1], marker="x", s=14, c=GREY, linewidths=0.9, zorder=1)
    ns = node_size if node_size is not None else (10 if graph.n_nodes < 2000 else 2)
    ax.scatter(pos[:, 0], pos[:, 1], s=ns, c="0.2", zorder=2, linewidths=0)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.autoscale_view()
    pad = typical_spacing(graph)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - 2.5 * pad, y1 + pad)  # room for the scale bar
    if bar:
        scale_bar(ax)
    return lc


def as_nodes(graph, path: Sequence) -> np.ndarray:
    """Node ids from a path given as node ids or (row, col) cells."""
    path = list(path)
    if path and isinstance(path[0], (tuple, list, np.ndarray)) and len(path[0]) == 2:
        return np.array([graph.node(tuple(int(v) for v in p)) for p in path], dtype=np.int64)
    return np.asarray(path, dtype=np.int64)


def _item(item):
    if isinstance(item, Mapping):
        return item.get("label"), item["path"], item.get("color"), item.get("style", "-")
    label, nodes, color = (list(item) + [None, None])[:3]
    return label, nodes, color, "-"


def draw_paths(
    ax, graph, paths: Sequence | None, legend: bool = True, markers: bool = True, legend_loc: str = "best"
) -> list:
    """Draw paths (``(label, path, color)`` or dicts with ``label, path, color, style``).

    Earlier paths are drawn wider, so paths that overlap stay visible. Start: white circle,
    goal: gold star (legend entries included). Returns the legend handles.
    """
    pos = positions(graph)
    handles = []
    paths = list(paths or ())
    ends = []
    for k, item in enumerate(paths):
        label, nodes, color, style = _item(item)
        nodes = as_nodes(graph, nodes)
        if len(nodes) == 0:
            continue
        lw = 2.2 + 1.8 * (len(paths) - 1 - k)
        (h,) = ax.plot(
            pos[nodes, 0],
            pos[nodes, 1],
            style,
            color=color,
            lw=lw,
            alpha=0.9,
            label=label,
            solid_capstyle="round",
            zorder=3 + k,
        )
        if label:
            handles.append(h)
        ends.append((nodes[0], nodes[-1]))
    if markers and ends:
        for s, g in set((int(a), int(b)) for a, b in ends):
            ax.plot(*pos[s], "o", ms=10, mfc="white", mec="black", mew=1.5, zorder=20)
            ax.plot(*pos[g], "*", ms=16, mfc="gold", mec="black", mew=1.0, zorder=20)
        handles += [
            Line2D([], [], ls="none", marker="o", ms=9, mfc="white", mec="black", label="start"),
            Line2D([], [], ls="none", marker="*", ms=13, mfc="gold", mec="black", label="goal"),
        ]
    if legend and handles:
        ax.legend(handles=handles, loc=legend_loc, fontsize=8, framealpha=0.85)
    return handles
