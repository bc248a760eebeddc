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

__all__ = ["GUESSES", "KINDS", "held_back_guesses", "leg_predictability"]

KINDS = ("same edge", "reverse edge", "same waypoint", "same source", "neighbour")
#: Guesses of a held-back leg's cost (:func:`held_back_guesses`); "own legs" is the check.
GUESSES = ("neighbours", "reverse edge", "blend", "own legs")


def _pairs_r(groups_a: dict, groups_b: dict, same: bool) -> dict:
    """Pearson r over every pair (x in group k of a, y in group k of b), both ways round."""
    xs, ys = [], []
    for k, a in groups_a.items():
        b = groups_b.get(k)
        if not b:
            continue
        for i, (ia, x) in enumerate(a):
            for j, (ib, y) in enumerate(b):
                if ia == ib or (same and j <= i):
                    continue  # a leg with itself; within one group each pair once
                xs += [x, y]
                ys += [y, x]
    n = len(xs) // 2
    if n < 3 or np.std(xs) == 0:
        return {"r": float("nan"), "pairs": n}
    return {"r": float(np.corrcoef(xs, ys)[0, 1]), "pairs": n}


def leg_predictability(
    legs: Iterable[tuple[int, int, float, dict]], graph, layers: Sequence[str] = ("current", "obstacle", "slope")
) -> dict:
    """``{layer: {kind: {"r", "pairs"}}}`` for the kinds in :data:`KINDS` (see the module docstring).

    ``legs``: ``(snapshot, edge, rate, {layer: cost})`` per leg (:func:`spikenav.paper.training_replay.load_schedule`).
    """
    src, dst = np.asarray(graph.edge_src), np.asarray(graph.edge_dst)
    rev = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(src, dst))}
    out: dict = {}
    rows = list(legs)
    for layer in layers:
        by_edge: dict = defaultdict(list)
        for k, (_, e, _, costs) in enumerate(rows):
            if layer in costs:
                by_edge[int(e)].append((k, float(costs[layer])))
        by_dst: dict = defaultdict(list)
        by_src: dict = defaultdict(list)
        for e, items in by_edge.items():
            by_dst[int(dst[e])] += [(k, (e, x)) for k, x in items]
            by_src[int(src[e])] += [(k, (e, x)) for k, x in items]
        reverse = {e: by_edge.get(rev.get((int(dst[e]), int(src[e])), -1), []) for e in by_edge}
        res = {
            "same edge": _pairs_r(by_edge, by_edge, same=True),
            "reverse edge": _pairs_r(by_edge, reverse, same=False),
            "same waypoint": _other_edges(by_dst),
            "same source": _other_edges(by_src),
            "neighbour": _neighbours(by_dst, graph),
        }
        # the reverse pairs were counted from both ends: each pair twice
        res["reverse edge"]["pairs"] //= 2
        out[layer] = res
    return out


def _other_edges(groups: dict) -> dict:
    """Pearson r over pairs of legs in one group that drove different edges."""
    split = {k: [(kk, x) for kk, (e, x) in items] for k, items in groups.items()}
    edge_of = {kk: e for items in groups.values() for kk, (e, _) in items}
    xs, ys = [], []
    for items in split.values():
        for i, (ka, x) in enumerate(items):
            for kb, y in items[i + 1 :]:
                if edge_of[ka] != edge_of[kb]:
                    xs += [x, y]
                    ys += [y, x]
    n = len(xs) // 2
    return {"r": float(np.corrcoef(xs, ys)[0, 1]) if n >= 3 and np.std(xs) > 0 else float("nan"), "pairs": n}


def _neighbours(by_dst: dict, graph) -> dict:
    """Pearson r over pairs (leg into a waypoint, leg into one of its neighbours)."""
    xs, ys = [], []
    for v, items in by_dst.items():
        for w in graph.neighbours(v):
            if int(w) <= v or int(w) not in by_dst:
                continue
            for _, (_, x) in items:
                for _, (_, y) in by_dst[int(w)]:
                    xs += [x, y]
                    ys += [y, x]
    n = len(xs) // 2
    return {"r": float(np.corrcoef(xs, ys)[0, 1]) if n >= 3 and np.std(xs) > 0 else float("nan"), "pairs": n}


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
    rev = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(src, dst))}
    back = np.array([rev.get((int(b), int(a)), -1) for a, b in zip(src, dst)])
    out: dict = {}
    for layer in layers:
        cost = np.array([float(r[3].get(layer, np.nan)) for r in rows])
        guess = {k: cost.copy() for k in GUESSES}
        for f in range(len(folds)):
            fit = (leg_fold != f) & np.isfinite(cost)
            em = _mean_by(edge[fit], cost[fit], n_e)
            nm = _mean_by(dst[edge[fit]], cost[fit], n_v)
            nb = np.array(
                [
                    np.nanmean(nm[graph.neighbours(v)]) if np.isfinite(nm[graph.neighbours(v)]).any() else np.nan
                    for v in range(n_v)
                ]
            )
            nb = np.where(np.isfinite(nb), nb, float(np.mean(cost[fit])))
            held = np.where(leg_fold == f)[0]
            e = edge[held]
            near = nb[dst[e]]
            back_mean = np.where(back[e] >= 0, em[np.maximum(back[e], 0)], np.nan)
            rv = np.where(np.isfinite(back_mean), back_mean, near)
            guess["neighbours"][held], guess["reverse edge"][held], guess["blend"][held] = near, rv, 0.5 * (rv + near)
        out[layer] = {k: _learned_r(edge, rate, g, n_e, learned[layer], scored) for k, g in guess.items()}
    return out


def _mean_by(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    cnt = np.bincount(index, minlength=n).astype(float)
    tot = np.bincount(index, weights=values, minlength=n)
    return np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)


def _learned_r(edge, rate, cost, n_e, learned, scored) -> float:
    """Pearson r of the delays the driven rule learns from ``cost`` (in leg order) with ``learned``."""
    delay = np.ones(n_e)
    for e, a, m in zip(edge, rate, cost):
        if np.isfinite(m):
            delay[e] += a * (m - delay[e])
    x, y = delay[scored], np.asarray(learned, float)[scored]
    return float(np.corrcoef(x, y)[0, 1]) if x.std() > 0 and y.std() > 0 else float("nan")
