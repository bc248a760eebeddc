"""Map figures for the command line: ``spikenav show`` and ``spikenav plan --figure``.

Both draw with :mod:`.mapplot` (coordinates from the model, one LineCollection for the
edges: fast on imported maps with 10^4+ edges) and write SVG or PNG by the file's suffix.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spikenav.core.errors import SpikenavError

#: Figure formats ``show`` and ``plan --figure`` write.
FORMATS = (".svg", ".png")


class FigureError(SpikenavError, ValueError):
    """The figure's file name has an unsupported suffix or names a directory."""


def check_output(path: str | Path) -> Path:
    """Refuse an output name before any work: suffix .svg or .png, not a directory."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise FigureError(f"figure {path}: give a file name ending in .svg or .png")
    if path.is_dir():
        raise FigureError(f"figure {path} is a directory")
    return path


def _size(graph) -> tuple[float, float]:
    xy = np.asarray(graph.xy, float)
    w, h = np.ptp(xy, axis=0) if len(xy) else (1.0, 1.0)
    aspect = float(h / w) if w > 0 else 1.0
    return 8.0, float(np.clip(7.0 * aspect, 4.0, 11.0))


def show_figure(model, layer: str | None = None, title: str | None = None):
    """The map: waypoints, removed cells, the learned cost per edge (one raw layer, or the
    combined default layers), never-driven edges grey; an imported Nav2 map as its image, a
    route graph with its own node ids.
    """
    import matplotlib.pyplot as plt

    from spikenav.report.mapimage import draw_map_image, imported_kind, label_nodes
    from spikenav.report.mapplot import draw_map, never_driven, scale_bar

    kind = imported_kind(model)
    fig, ax = plt.subplots(figsize=_size(model.graph), constrained_layout=True)
    if kind == "map":
        draw_map_image(ax, model, layer)
        scale_bar(ax)
        ax.set_title(title or f"{model.graph.n_nodes} waypoints on the imported map")
        return fig
    grey = None if kind else never_driven(model.layers)
    word = "" if kind else "learned "
    if layer is not None:
        values = model.layers[layer]
        label = f"{word}{layer} cost (raw, 1-10)"
    else:
        cm = model.costmap(None)
        values = cm.values
        label = f"{word}cost: {' + '.join(cm.layers)}, rescaled to 1-10"
    draw_map(ax, model.graph, values, grey=grey, label=label)
    if kind == "route graph":
        label_nodes(ax, model)
    _legend_below(ax, [], grey)
    ax.set_title(title or f"{model.graph.n_nodes} waypoints, {model.graph.n_edges} edges")
    return fig


def plan_figure(model, result, layers=None, delay_resolution: int = 1, title: str | None = None):
    """The route of ``result`` on the map coloured by the combined cost of the chosen layers;
    an imported Nav2 map is drawn as its image, a route graph with its own node ids.
    """
    return routes_figure(
        model,
        [result],
        ["#e4007c"],
        layers,
        delay_resolution,
        title or f"{result.planner} route {route_ends(model, result.nodes)}",
    )


def routes_figure(model, results, colours, layers=None, delay_resolution: int = 1, title: str | None = None):
    """Several routes (plan results, each in its colour) on one map, as :func:`plan_figure` draws one."""
    import matplotlib.pyplot as plt

    from spikenav.report.mapimage import draw_map_image, imported_kind, label_nodes
    from spikenav.report.mapplot import draw_map, draw_paths, never_driven, scale_bar

    cm = model.costmap(layers, delay_resolution)
    kind = imported_kind(model)
    fig, ax = plt.subplots(figsize=_size(model.graph), constrained_layout=True)
    grey = None if kind else never_driven(model.layers)
    if kind == "map":
        draw_map_image(ax, model, cm.layers)
    else:
        draw_map(
            ax, model.graph, cm.values, grey=grey, label=f"cost: {' + '.join(cm.layers)}, rescaled to 1-10", bar=False
        )
        if kind == "route graph":
            label_nodes(ax, model)
    items = [
        (f"{r.planner}: {r.length_m:.1f} m, cost {r.normalized_cost:.2f}", r.nodes, c) for r, c in zip(results, colours)
    ]
    handles = draw_paths(ax, model.graph, items, legend=False)
    scale_bar(ax)
    _legend_below(ax, handles, grey)
    ax.set_title(title or f"routes {route_ends(model, results[0].nodes)}")
    return fig


def route_ends(model, nodes) -> str:
    """``"(r, c) -> (r, c)"``, or ``"node ID -> node ID"`` in a route graph's own ids."""
    from spikenav.formats.nav2.waypoints import path_ids

    ends = [int(nodes[0]), int(nodes[-1])]
    ids = path_ids(model, ends)
    if ids is not None:
        return f"node {ids[0]} -> node {ids[1]}"
    a, b = (tuple(int(v) for v in model.graph.rowcol[k]) for k in ends)
    return f"{a} -> {b}"


def _legend_below(ax, handles, grey) -> None:
    """The legend under the axes, where it hides neither the route nor the scale bar."""
    from matplotlib.lines import Line2D

    from spikenav.report.mapplot import GREY

    handles = list(handles)
    if grey is not None and np.any(grey):
        handles.append(Line2D([], [], color=GREY, lw=2, label="never driven (initial cost)"))
    if not handles:
        return
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        ncol=min(len(handles), 4),
        fontsize=8,
        frameon=False,
    )


def write(fig, path: str | Path) -> Path:
    """Save ``fig`` to ``path`` (.svg or .png, checked first) and return the path written."""
    from spikenav.report.figures import save_figure

    return save_figure(fig, check_output(path))
