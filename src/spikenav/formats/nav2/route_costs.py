"""A route graph's costs in its own units <-> the model's costs on [1, 10].

A layer of a Route Server graph whose costs leave [1, 10] is mapped affinely onto it when read
(:func:`to_unit`), with the range and the original values kept in ``meta["route_graph"]``;
writing maps it back (:func:`from_unit`, :func:`layer_costs`), so unchanged edges keep their
original numbers.
"""

from __future__ import annotations

import numpy as np


def to_unit(vals: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Costs in ``[lo, hi]`` -> the model's [1, 10] (affine; a constant layer -> 1)."""
    if hi <= lo:
        return np.ones_like(vals)
    return np.clip(1.0 + 9.0 * (vals - lo) / (hi - lo), 1.0, 10.0)


def from_unit(vals: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Inverse of :func:`to_unit`."""
    return lo + (np.asarray(vals, np.float64) - 1.0) * (hi - lo) / 9.0


def layer_costs(model, name: str) -> np.ndarray:
    """One layer's per-edge costs in its original units (unchanged edges: the imported numbers)."""
    v = model.layers[name]
    rg = model.meta.get("route_graph") if isinstance(model.meta, dict) else None
    if not isinstance(rg, dict) or rg.get("ranges", {}).get(name) is None:
        return v.copy()
    lo, hi = rg["ranges"][name]
    out = from_unit(v, lo, hi)
    orig = np.asarray(rg["original"][name], np.float64)
    unit = np.asarray(rg["unit_values"][name], np.float64)
    if len(orig) == len(v):
        same = unit == v
        out[same] = orig[same]
    return out
