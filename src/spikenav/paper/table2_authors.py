"""Table II and Fig. 6: every ordered pair at grid distance >= 2 on the learned map.

The experiment itself is :func:`spikenav.paper.evaluation.reproduce_table2`; this module puts
its rows beside the published ones and builds Fig. 6's curves (mean cost of the pairs whose
minimum path length is at least x, with 99 % CI bands) from its per-pair arrays.
"""

from __future__ import annotations

import numpy as np

from spikenav.paper import published as paper


def run_table2(model, readout: str = "legacy", delay_resolution: int = 1, **kwargs) -> dict:
    """The experiment's result (planner key -> row, plus ``_meta``), per-pair arrays kept for Fig. 6."""
    from spikenav.paper.evaluation import reproduce_table2

    kwargs.setdefault("keep_per_pair", True)
    return reproduce_table2(model, readout=readout, delay_resolution=delay_resolution, **kwargs)


def rows_beside_paper(result: dict) -> list[dict]:
    """One row per planner: ours and the paper's length and normalized cost."""
    rows = []
    for key, row in result.items():
        if key.startswith("_") or not isinstance(row, dict) or "normalized_cost" not in row:
            continue
        pub = paper.TABLE2.get(key, {})
        rows.append(
            {
                "planner": paper.LABELS.get(key, key),
                "n": row.get("n"),
                "length_m": row.get("length_m"),
                "paper length_m": pub.get("length_m"),
                "normalized_cost": row.get("normalized_cost"),
                "paper normalized_cost": pub.get("normalized_cost"),
                "p_value": row.get("p_value"),
            }
        )
    return rows


def _per_pair(row: dict, name: str):
    pp = row.get("per_pair")
    return np.asarray(pp[name], float) if isinstance(pp, dict) and pp.get(name) is not None else None


def fig6_curves(result: dict, reference: str | None = None, confidence: float = 0.99, n_points: int = 40) -> dict:
    """Fig. 6 curves ``{planner: {x, mean, lo, hi}}`` from the per-pair arrays of ``result``.

    x is the minimum path length considered (m): by default the per-pair length of the
    ``naive`` planner (shortest Euclidean path), else the row's own length; the bands come from
    :func:`spikenav.paper.stats.cost_vs_distance`.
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
    from spikenav.paper.stats import cost_vs_distance

    c = cost_vs_distance(x, cost, level=confidence, n_points=n_points)
    return {k: list(c[k]) for k in ("x", "mean", "lo", "hi")}
