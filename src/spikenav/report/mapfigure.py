"""Map figures for the command line: ``spikenav show`` and ``spikenav plan --figure``.

Both draw with :mod:`.mapplot` (coordinates from the model, one LineCollection for the
edges: fast on imported maps with 10^4+ edges) and write SVG or PNG by the file's suffix.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SpikenavError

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
    combined default layers), never-driven edges grey."""
    import matplotlib.pyplot as plt

    from .mapplot import draw_map, never_driven

    fig, ax = plt.subplots(figsize=_size(model.graph), constrained_layout=True)
    grey = never_driven(model.layers)
    if layer is not None:
        values = model.layers[layer]
        label = f"learned {layer} cost (raw, 1-10)"
    else:
        cm = model.costmap(None)
        values = cm.values
        label = f"learned cost: {' + '.join(cm.layers)}, rescaled to 1-10"
    draw_map(ax, model.graph, values, grey=grey, label=label)
    from .figures import _grey_note

    _grey_note(ax, grey)
    ax.set_title(title or f"{model.graph.n_nodes} waypoints, {model.graph.n_edges} edges")
    return fig


def plan_figure(model, result, layers=None, delay_resolution: int = 1, title: str | None = None):
    """The route of ``result`` on the map coloured by the combined cost of the chosen layers."""
    import matplotlib.pyplot as plt

    from .figures import _grey_note
    from .mapplot import draw_map, draw_paths, never_driven

    cm = model.costmap(layers, delay_resolution)
    fig, ax = plt.subplots(figsize=_size(model.graph), constrained_layout=True)
    grey = never_driven(model.layers)
    draw_map(ax, model.graph, cm.values, grey=grey, label=f"cost: {' + '.join(cm.layers)}, rescaled to 1-10")
    draw_paths(ax, model.graph, [(f"{result.planner}: {result.length_m:.1f} m, cost {result.normalized_cost:.2f}",
                                  result.nodes, "#e4007c")])
    _grey_note(ax, grey)
    s, g = result.path[0], result.path[-1]
    ax.set_title(title or f"{result.planner} route {tuple(s)} -> {tuple(g)}")
    return fig


def write(fig, path: str | Path) -> Path:
    from .figures import save_figure

    return save_figure(fig, check_output(path))
