"""Table II and Fig. 6: every ordered pair at grid distance >= 2 on the learned map.

The experiment itself is :func:`spikenav.experiments.table2.reproduce_table2`; this module puts
its rows beside the published ones and builds Fig. 6's curves (mean cost of the pairs whose
minimum path length is at least x, with 99 % CI bands) from its per-pair arrays.
"""

from __future__ import annotations

import numpy as np

from ..errors import SpikenavError
from . import paper


class Table2Unavailable(SpikenavError, RuntimeError):
    """``spikenav.experiments.table2`` is not installed in this tree."""


def _experiment():
    try:
        from ..experiments.table2 import reproduce_table2
    except ImportError as exc:
        raise Table2Unavailable(f"spikenav.experiments.table2 is not available ({exc})") from None
    return reproduce_table2


def run_table2(model, readout: str = "legacy", delay_resolution: int = 1, **kwargs) -> dict:
    """The experiment's result (planner key -> row, plus whatever extra keys it returns)."""
    return _experiment()(model, readout=readout, delay_resolution=delay_resolution, **kwargs)


def rows_beside_paper(result: dict) -> list[dict]:
    """One row per planner: ours and the paper's length and normalized cost."""
    rows = []
    for key, row in result.items():
        if key.startswith("_") or not isinstance(row, dict) or "normalized_cost" not in row:
            continue
        pub = paper.TABLE2.get(key, {})
        rows.append({"planner": paper.LABELS.get(key, key), "n": row.get("n"),
                     "length_m": row.get("length_m"), "paper length_m": pub.get("length_m"),
                     "normalized_cost": row.get("normalized_cost"), "paper normalized_cost": pub.get("normalized_cost"),
                     "p_value": row.get("p_value")})
    return rows


def _per_pair(row: dict, name: str):
    for k in (name, f"{name}s", f"per_pair_{name}", f"{name}_per_pair"):
        v = row.get(k)
        if v is not None and np.ndim(v) == 1 and len(v) > 1:
            return np.asarray(v, float)
    pp = row.get("per_pair")
    if isinstance(pp, dict) and pp.get(name) is not None:
        return np.asarray(pp[name], float)
    return None


def fig6_curves(result: dict, reference: str | None = None, confidence: float = 0.99, n_points: int = 40) -> dict:
    """Fig. 6 curves ``{planner: {x, mean, lo, hi}}`` from the per-pair arrays of ``result``.

    x is the minimum path length considered (m): by default the per-pair length of the
    ``naive`` planner (shortest Euclidean path), else the row's own length. Uses
    :func:`spikenav.experiments.stats.cost_vs_distance` when it accepts plain arrays, else a
    direct Student-t interval.
    """
    rows = {k: v for k, v in result.items() if not k.startswith("_") and isinstance(v, dict)}
    ref = reference or ("naive" if "naive" in rows else None)
    x_ref = _per_pair(rows[ref], "length_m") if ref else None
    curves = {}
    for key, row in rows.items():
        cost = _per_pair(row, "normalized_cost")
        x = x_ref if x_ref is not None and cost is not None and len(x_ref) == len(cost) else _per_pair(row, "length_m")
        if cost is None or x is None or len(x) != len(cost):
            continue
        curves[key] = _curve(x, cost, confidence, n_points)
    return curves


def _curve(x, cost, confidence, n_points) -> dict:
    try:
        from ..experiments.stats import cost_vs_distance

        c = cost_vs_distance(x, cost, confidence=confidence)
        if isinstance(c, dict) and {"x", "mean"} <= set(c):
            return {k: np.asarray(c[k], float).tolist() for k in ("x", "mean", "lo", "hi") if c.get(k) is not None}
    except Exception:  # not there yet, or another signature: fall back to the direct interval
        pass
    from scipy import stats

    grid = np.unique(np.quantile(x, np.linspace(0, 0.95, n_points)))
    xs, mean, lo, hi = [], [], [], []
    for g in grid:
        sel = cost[x >= g]
        if len(sel) < 3:
            break
        m, se = float(sel.mean()), float(sel.std(ddof=1) / np.sqrt(len(sel)))
        h = float(stats.t.ppf(0.5 + confidence / 2, len(sel) - 1) * se)
        xs.append(float(g)); mean.append(m); lo.append(m - h); hi.append(m + h)
    return {"x": xs, "mean": mean, "lo": lo, "hi": hi}


def swp_only_table2(model, readout: str = "legacy", delay_resolution: int = 1, min_grid_distance: int = 2) -> dict:
    """Stand-in used only while :mod:`spikenav.experiments.table2` is absent: the SWP row alone.

    Every ordered pair at grid (Chebyshev) distance >= ``min_grid_distance``, planned with the
    SWP on layers [0, 1, 4, 5]; returns ``{"swp": {n, length_m, normalized_cost, p_value: None,
    length_m_per_pair, normalized_cost_per_pair}, "_meta": {...}}``.
    """
    from ..io.legacy import LEGACY_QUERY

    g = model.graph
    layers = list(LEGACY_QUERY)
    planner = model.planner("swp", layers, delay_resolution, readout=readout)
    values = model.costmap(layers, delay_resolution).values
    lengths, costs = [], []
    for s in range(g.n_nodes):
        far = np.nonzero(g.grid_distance(s, np.arange(g.n_nodes)) >= min_grid_distance)[0]
        for d in far:
            e = g.path_edges(planner.plan_nodes(s, int(d)))
            lengths.append(float(g.edge_length_m[e].sum()))
            costs.append(float(values[e].sum()))
    row = {"n": len(costs), "length_m": float(np.mean(lengths)), "normalized_cost": float(np.mean(costs)),
           "p_value": None, "length_m_per_pair": lengths, "normalized_cost_per_pair": costs}
    return {"swp": row, "_meta": {"source": "spikenav.reproduce.table2.swp_only_table2 (experiments.table2 absent)",
                                  "readout": readout, "delay_resolution": int(delay_resolution),
                                  "min_grid_distance": int(min_grid_distance)}}
