"""How well one of the authors' leg readings predicts another: what a held-back score can rest on.

The replay (:mod:`spikenav.paper.training_replay`) scores the twin on the edges into waypoints
its fit did not see. Whatever the twin, it can only predict those edges from the other legs.
:func:`leg_predictability` measures, on the authors' own legs (the costs the driven rule
implies, :func:`spikenav.paper.training_authors.explains`), how well a leg's cost is predicted
by another leg of each kind (Pearson r over all such pairs, both ways round):

``same edge``
    another drive of the same edge (not available for a held-back edge: its drives are all held back);
``reverse edge``
    a drive of the edge back (into the waypoint the held-back edge leaves, so usually fitted);
``same waypoint``
    a drive of another edge into the same waypoint (held back too);
``same source``
    a drive of another edge out of the same waypoint;
``neighbour``
    a drive of an edge into a neighbouring waypoint (what a spatial fill rests on).

:func:`held_back_guesses` goes one step further, without any simulator: it learns with the
authors' own rates, each leg into a fold's waypoints reading a guess made from the other folds'
legs only, and scores the delays as the replay does.

Examples
--------
>>> from spikenav import WaypointGraph
>>> g = WaypointGraph.grid(2, 2)
>>> e01, e10 = g.edge_id(0, 1), g.edge_id(1, 0)
>>> legs = [(1, e01, 0.5, {"current": 3.0}), (2, e10, 0.5, {"current": 2.0}), (3, e01, 0.5, {"current": 3.2}),
...         (4, e10, 0.5, {"current": 1.9}), (5, e01, 0.5, {"current": 2.9})]
>>> r = leg_predictability(legs, g, layers=("current",))["current"]
>>> r["same edge"]["pairs"], round(r["same edge"]["r"], 2), round(r["reverse edge"]["r"], 2)
(4, 0.92, -0.97)
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence

import numpy as np

from spikenav.worlds.aldrich.fit import node_means

__all__ = ["GUESSES", "KINDS", "held_back_guesses", "leg_predictability"]

KINDS = ("same edge", "reverse edge", "same waypoint", "same source", "neighbour")
#: Guesses of a held-back leg's cost (:func:`held_back_guesses`); "own legs" is the check.
GUESSES = ("neighbours", "reverse edge", "blend", "own legs")


def _pairs_r(pairs: list[tuple[float, float]]) -> dict:
    """Pearson r over ``pairs`` of leg costs taken both ways round (neither leg comes first), and their count."""
    if len(pairs) < 3:
        return {"r": float("nan"), "pairs": len(pairs)}
    a = np.array(pairs, dtype=np.float64)
    x, y = np.concatenate([a[:, 0], a[:, 1]]), np.concatenate([a[:, 1], a[:, 0]])
    return {"r": float(np.corrcoef(x, y)[0, 1]) if x.std() > 0 else float("nan"), "pairs": len(pairs)}


def leg_predictability(
    legs: Iterable[tuple[int, int, float, dict]], graph, layers: Sequence[str] = ("current", "obstacle", "slope")
) -> dict:
    """``{layer: {kind: {"r", "pairs"}}}`` for the kinds in :data:`KINDS` (see the module docstring).

    ``legs``: ``(snapshot, edge, rate, {layer: cost})`` per leg (:func:`spikenav.paper.training_replay.load_schedule`).
    """
    src, dst, back = np.asarray(graph.edge_src), np.asarray(graph.edge_dst), graph.reverse_edge
    rows = list(legs)
    out: dict = {}
    for layer in layers:
        by_edge: dict = defaultdict(list)
        for _, e, _, costs in rows:
            if layer in costs:
                by_edge[int(e)].append(float(costs[layer]))
        by_dst: dict = defaultdict(list)
        by_src: dict = defaultdict(list)
        for e, xs in by_edge.items():
            by_dst[int(dst[e])] += [(e, x) for x in xs]
            by_src[int(src[e])] += [(e, x) for x in xs]
        into = {v: [x for _, x in items] for v, items in by_dst.items()}
        out[layer] = {
            "same edge": _pairs_r([(x, y) for xs in by_edge.values() for i, x in enumerate(xs) for y in xs[i + 1 :]]),
            "reverse edge": _pairs_r(
                [(x, y) for e, xs in by_edge.items() if e < back[e] for x in xs for y in by_edge.get(int(back[e]), [])]
            ),
            "same waypoint": _pairs_r(_other_edge_pairs(by_dst)),
            "same source": _pairs_r(_other_edge_pairs(by_src)),
            "neighbour": _pairs_r(
                [
                    (x, y)
                    for v in into
                    for w in graph.neighbours(v)
                    if int(w) > v
                    for x in into[v]
                    for y in into.get(int(w), [])
                ]
            ),
        }
    return out


def _other_edge_pairs(groups: dict) -> list[tuple[float, float]]:
    """Pairs of legs in one group (``(edge, cost)`` items) that drove different edges."""
    return [(x, y) for items in groups.values() for i, (e, x) in enumerate(items) for f, y in items[i + 1 :] if e != f]


def held_back_guesses(
    legs, graph, learned: dict, scored: np.ndarray, folds, layers=("current", "obstacle", "slope")
) -> dict:
    """``{layer: {guess: r}}``: the driven rule at the authors' rates on guessed leg costs.

    A leg into a waypoint of fold f reads a guess made from the legs into the other folds:
    ``neighbours`` the mean of the neighbouring waypoints' in-legs, ``reverse edge`` the
    reverse edge's mean (else the neighbours'), ``blend`` half of each, ``own legs`` its own
    cost (the check: the rule and rates give back the authors' delays). r is Pearson's over the
    ``scored`` edges (the authors' driven ones) against ``learned`` (``wp_350``), pooled.
    """
    rows = list(legs)
    src, dst = np.asarray(graph.edge_src), np.asarray(graph.edge_dst)
    n_e, n_v = len(src), graph.n_nodes
    edge = np.array([int(r[1]) for r in rows], np.int64)
    rate = np.array([float(r[2]) for r in rows])
    fold_of = np.full(n_v, -1)
    for f, part in enumerate(folds):
        fold_of[np.asarray(part, np.int64)] = f
    leg_fold = fold_of[dst[edge]]
    back = graph.reverse_edge
    out: dict = {}
    for layer in layers:
        cost = np.array([float(r[3].get(layer, np.nan)) for r in rows])
        guess = {k: cost.copy() for k in GUESSES}
        for f in range(len(folds)):
            fit = (leg_fold != f) & np.isfinite(cost)
            em = node_means(edge, cost, fit, n_e)  # per edge: the means "into" each edge id
            nm = node_means(dst[edge], cost, fit, n_v)
            nb = np.array([_nanmean(nm[graph.neighbours(v)]) for v in range(n_v)])
            nb = np.where(np.isfinite(nb), nb, float(np.mean(cost[fit])))
            held = np.where(leg_fold == f)[0]
            e = edge[held]
            near = nb[dst[e]]
            back_mean = np.where(back[e] >= 0, em[np.maximum(back[e], 0)], np.nan)
            rv = np.where(np.isfinite(back_mean), back_mean, near)
            guess["neighbours"][held], guess["reverse edge"][held], guess["blend"][held] = near, rv, 0.5 * (rv + near)
        out[layer] = {k: _learned_r(edge, rate, g, n_e, learned[layer], scored) for k, g in guess.items()}
    return out


def _nanmean(values: np.ndarray) -> float:
    """The mean of the finite values, NaN when there are none (no warning)."""
    ok = np.isfinite(values)
    return float(values[ok].mean()) if ok.any() else float("nan")


def _learned_r(edge, rate, cost, n_e, learned, scored) -> float:
    """Pearson r of the delays the driven rule learns from ``cost`` (in leg order) with ``learned``."""
    delay = np.ones(n_e)
    for e, a, m in zip(edge, rate, cost):
        if np.isfinite(m):
            delay[e] += a * (m - delay[e])
    x, y = delay[scored], np.asarray(learned, float)[scored]
    return float(np.corrcoef(x, y)[0, 1]) if x.std() > 0 and y.std() > 0 else float("nan")
