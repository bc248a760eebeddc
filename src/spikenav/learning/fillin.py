"""The fill-in of never-learned delays (the authors' ``fixwgts.py``, 2023-10-31).

Table II's network ``fixed_wgts.pkl`` is ``wps/wp_350.pkl`` after this step. For each of the
layers current, obstacle, slope and blocked (0, 1, 4, 5), and each waypoint, look at the
delays into it: if exactly one is above 1, every incoming delay still at exactly 1 is set to
that value; if several but not all are above 1, every one still at 1 is set to their mean.
Waypoints are visited in id order and a layer's values are read before its waypoint's are
set, as the released script did (a waypoint's incoming delays are its own, so the order does
not change the result).
"""

from __future__ import annotations

import numpy as np

from spikenav.core.layers import COST_MIN

#: The layers the released fill-in touches (the ones the paper plans with).
FILL_LAYERS = ("current", "obstacle", "slope", "blocked")


def fill_values(values: np.ndarray, in_indptr: np.ndarray, in_edges: np.ndarray) -> tuple[np.ndarray, int]:
    """One layer filled in (a new array) and how many delays changed."""
    out = np.array(values, dtype=np.float64, copy=True)
    changed = 0
    for i in range(len(in_indptr) - 1):
        into = in_edges[in_indptr[i]: in_indptr[i + 1]]
        vals = out[into]
        above = vals > COST_MIN
        count = int(above.sum())
        if count == 0 or count == len(vals):
            continue
        fill = float(vals[above][0]) if count == 1 else float(np.mean(vals[above]))
        at_one = into[vals == COST_MIN]
        out[at_one] = fill
        changed += len(at_one)
    return out, changed


def fill_unlearned(model, layers=FILL_LAYERS):
    """A copy of ``model`` with the never-learned delays filled in, and the count per layer.

    Returns ``(model, {"edges": n edges with any change, layer: n delays changed})``.
    """
    out = model.copy()
    g = out.graph
    counts: dict[str, int] = {}
    touched = np.zeros(g.n_edges, dtype=bool)
    for name in layers:
        if name not in out.layers.names:
            continue
        before = out.layers[name]
        filled, counts[name] = fill_values(before, g.in_indptr, g.in_edges)
        touched |= filled != before
        out.layers[name] = filled
    out.meta = {**out.meta, "fill_in": {"layers": list(counts), "changed": dict(counts)}}
    return out, {"edges": int(touched.sum()), **counts}
