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

from collections.abc import Sequence
from typing import Any, Protocol, TypeVar

import numpy as np
import numpy.typing as npt

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import COST_MIN, CostLayers

#: The layers the released fill-in touches (the ones the paper plans with).
FILL_LAYERS = ("current", "obstacle", "slope", "blocked")


class FillableModel(Protocol):
    """What the fill-in reads and copies: a :class:`spikenav.Model`."""

    graph: WaypointGraph
    layers: CostLayers
    meta: dict[str, Any]

    def copy(self: _M) -> _M:
        """Return an independent copy of the model."""
        ...


_M = TypeVar("_M", bound=FillableModel)


def fill_values(
    values: npt.NDArray[np.float64], in_indptr: npt.NDArray[np.int64], in_edges: npt.NDArray[np.int64]
) -> tuple[npt.NDArray[np.float64], int]:
    """One layer filled in (a new array) and how many delays changed."""
    out = np.array(values, dtype=np.float64, copy=True)
    changed = 0
    for i in range(len(in_indptr) - 1):
        into = in_edges[in_indptr[i] : in_indptr[i + 1]]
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


def fill_unlearned(model: _M, layers: Sequence[str] = FILL_LAYERS) -> tuple[_M, dict[str, int]]:
    """A copy of ``model`` with the never-learned delays filled in, and the count per layer.

    Parameters
    ----------
    model : Model
        The learned model (not changed).
    layers : sequence of str
        The layers to fill (those ``model`` lacks are skipped).

    Returns
    -------
    model : Model
        The copy, its ``meta["fill_in"]`` saying what changed.
    counts : dict of str to int
        ``{"edges": edges with any change, layer: delays changed}``.

    Examples
    --------
    >>> from spikenav.learning import fill_unlearned
    >>> from spikenav import Model, WaypointGraph
    >>> model = Model(WaypointGraph.grid(1, 3))
    >>> g = model.graph
    >>> model.layers.set("current", [g.edge_id(0, 1)], 6.0)  # one delay into waypoint 1 learned
    >>> filled, counts = fill_unlearned(model)
    >>> float(filled.layers["current"][g.edge_id(2, 1)]), counts["current"]
    (6.0, 1)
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
