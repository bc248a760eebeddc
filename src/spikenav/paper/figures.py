"""The paper's figures from reproduction results (drawing is done by :mod:`spikenav.report.figures`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from spikenav.formats.authors.legacy import LEGACY_QUERY


def farthest_pair(graph) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two waypoints farthest apart (haversine; ties -> lowest ids): Fig. 3's "long route"."""
    from spikenav.core.graph import haversine_m

    ll = graph.latlon
    if ll is None:
        d = np.linalg.norm(graph.xy[:, None, :] - graph.xy[None, :, :], axis=-1)
    else:
        d = haversine_m(ll[:, None, 0], ll[:, None, 1], ll[None, :, 0], ll[None, :, 1])
    i, j = np.unravel_index(int(np.argmax(d)), d.shape)
    return graph.cell(int(i)), graph.cell(int(j))


def fig3_paths(model, start=None, goal=None, readout: str = "legacy") -> dict:
    """SWP paths minimising each single cost (current, obstacle, slope) on a long route.

    Returns ``{"start", "goal", "paths": {layer: {path, normalized_cost, length_m}}}``; the
    cost of each path is scored on its own single-layer map.
    """
    if start is None or goal is None:
        start, goal = farthest_pair(model.graph)
    out: dict[str, Any] = {"start": list(start), "goal": list(goal), "readout": readout, "paths": {}}
    for layer in ("current", "obstacle", "slope"):
        if layer not in model.layers:
            continue
        r = model.plan(start, goal, layers=[layer], planner="swp", readout=readout)
        out["paths"][layer] = {
            "path": [list(c) for c in r.path],
            "normalized_cost": r.normalized_cost,
            "length_m": r.length_m,
        }
    return out


def fig3(model, info: dict, title: str | None = None):
    """Fig. 3: combined cost map (layers 0,1,4,5) with the three single-cost paths."""
    from spikenav.report.figures import PATH_COLORS, plot_costmap

    values = model.costmap(list(LEGACY_QUERY)).values
    paths = [(f"min {k}", [tuple(c) for c in v["path"]], PATH_COLORS[k]) for k, v in info["paths"].items()]
    return plot_costmap(
        model.graph,
        values,
        paths,
        title or f"combined cost map; paths {tuple(info['start'])} -> {tuple(info['goal'])}",
        label="mean incoming combined cost",
    )


def wave_gif(model, start, goal, out_gif, readout: str = "legacy"):
    """Spike-wave GIF of the SWP on the combined map from ``start`` to ``goal``."""
    from spikenav.report.figures import animate_wave

    r = model.plan(tuple(start), tuple(goal), layers=list(LEGACY_QUERY), planner="swp", readout=readout)
    return animate_wave(model.graph, r.first_spike, r.nodes, out_gif)
