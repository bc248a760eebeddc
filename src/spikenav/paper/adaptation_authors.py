"""Fig. 5: re-planning after the map was updated with a manually placed obstacle.

The route (12, 11) -> (5, 11) is planned with the SWP on the network before the obstacle
(``chkpt.pkl``) and after the first and second update (``adaptive/trial1.pkl``,
``trial2.pkl``). With the ``legacy`` readout (the default: the released planner's trace-back)
the paths planned on ``chkpt.pkl`` and ``trial1.pkl`` are exactly the routes driven in
``trial1.txt`` and ``trial2.txt``.

Between consecutive networks the per-edge change of the combined map (layers [0, 1, 4, 5],
rescaled, float) is reported, with the largest changes and, for each, the change per raw layer.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.formats.authors.legacy import LEGACY_QUERY
from spikenav.model import import_legacy
from spikenav.paper.learning_authors import same_graph

ROUTE = ((12, 11), (5, 11))


class AdaptationError(SpikenavError, ValueError):
    """The networks cannot be compared (different waypoints or edges)."""


def edge_cells(graph, e: int) -> list[list[int]]:
    """Return the ``[row, col]`` cells of edge ``e``'s source and target."""
    return [list(graph.cell(int(graph.edge_src[e]))), list(graph.cell(int(graph.indices[e])))]


def adaptation(
    paths: Sequence[str | Path],
    start=ROUTE[0],
    goal=ROUTE[1],
    readout: str = "legacy",
    top: int = 10,
    layers=LEGACY_QUERY,
    models=None,
) -> dict:
    """Plan ``start -> goal`` on each network and diff consecutive combined maps.

    Parameters
    ----------
    paths : network pickles in update order (before, after 1st, after 2nd, ...).
    readout : SWP readout (``legacy`` as the released planner, or ``causal``).
    top : how many of the largest per-edge changes to list per update.
    models : optional already imported models (same order as ``paths``).

    Returns
    -------
    dict
        ``{"start", "goal", "readout", "layers", "networks": [{file, path, normalized_cost,
        length_m, delay_cost}], "changes": [{from, to, n_changed, max_abs_change,
        mean_abs_change, largest: [{edge, before, after, change, layer_changes}]}],
        "paths_differ": any two consecutive paths differ, "all_distinct": all paths differ}``.
    """
    if len(paths) < 2:
        raise AdaptationError("give the network before the update and at least one after")
    models = models or [import_legacy(p) for p in paths]
    names = [
        Path(p).name if Path(p).parent.name in ("", ".") else f"{Path(p).parent.name}/{Path(p).name}" for p in paths
    ]
    for name, m in zip(names[1:], models[1:]):
        if not same_graph(m, models[0]):
            raise AdaptationError(f"{name} has other waypoints or edges than {names[0]}")
    layers = list(layers)
    nets = [_planned(name, m, start, goal, layers, readout) for name, m in zip(names, models)]
    changes = [
        _change(models[0].graph, na, a, nb, b, layers, top)
        for (na, a), (nb, b) in zip(zip(names, models), zip(names[1:], models[1:]))
    ]
    ps = [tuple(map(tuple, n["path"])) for n in nets]
    return {
        "start": list(start),
        "goal": list(goal),
        "readout": readout,
        "layers": layers,
        "networks": nets,
        "changes": changes,
        "paths_differ": any(p != q for p, q in zip(ps, ps[1:])),
        "all_distinct": len(set(ps)) == len(ps),
    }


def _planned(name: str, model, start, goal, layers: list[str], readout: str) -> dict:
    """One network's SWP route ``start -> goal`` (an entry of ``networks``)."""
    r = model.plan(start, goal, layers=layers, planner="swp", readout=readout)
    return {
        "file": name,
        "path": [list(c) for c in r.path],
        "nodes": list(r.nodes),
        "normalized_cost": r.normalized_cost,
        "length_m": r.length_m,
        "delay_cost": r.delay_cost,
    }


def _change(g, na: str, a, nb: str, b, layers: list[str], top: int) -> dict:
    """The per-edge change of the combined map from network ``a`` to ``b`` (an entry of ``changes``)."""
    va, vb = a.costmap(layers).values, b.costmap(layers).values
    d = vb - va
    order = np.argsort(-np.abs(d), kind="stable")[: max(int(top), 0)]
    raw_a = np.stack([a.layers[n] for n in layers])
    raw_b = np.stack([b.layers[n] for n in layers])
    largest = [
        {
            "edge": edge_cells(g, e),
            "before": float(va[e]),
            "after": float(vb[e]),
            "change": float(d[e]),
            "layer_changes": {n: float(raw_b[k, e] - raw_a[k, e]) for k, n in enumerate(layers)},
        }
        for e in order
        if d[e] != 0
    ]
    return {
        "from": na,
        "to": nb,
        "n_changed": int(np.count_nonzero(d)),
        "max_abs_change": float(np.abs(d).max()),
        "mean_abs_change": float(np.abs(d).mean()),
        "largest": largest,
        "delta": d.tolist(),
    }
