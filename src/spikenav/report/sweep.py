"""Sweep summary: each metric across each axis, with Student-t 95% confidence intervals over seeds.

The table has one row per combination of the non-seed axes; each metric cell is the mean over
the seeds of that combination with its 95% t interval (:func:`spikenav.paper.stats.
confidence_interval`). Each figure shows one metric against one axis: for every axis value, the
mean and 95% interval over the cells with that value (pooled over the other non-seed axes when
there are several), one line per planner. Written as ``DIR/report.html`` plus one PNG per figure
in ``DIR/figures/``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from spikenav.paper.stats import confidence_interval

#: Confidence level of every interval in the sweep summary.
LEVEL = 0.95

#: (experiment, metric, label) shown per planner; metrics of experiments without planners below.
PLANNER_METRICS = (
    ("table2", "normalized_cost", "Table II mean normalized cost"),
    ("table2", "length_m", "Table II mean length (m)"),
    ("table1", "normalized_cost", "Table I (sim) normalized cost"),
    ("table1", "charge_As", "Table I (sim) charge (A s)"),
)
SCALAR_METRICS = (
    ("training", "mse_truth_last", "MSE vs truth after training"),
    ("adaptation", "avoids_after_updates", "adaptation: final path avoids the obstacle"),
)


#: Human names of the sweep axes (table headers, figure captions).
AXIS_NAMES = {
    "seed": "seed",
    "trials": "trials",
    "tau": "tau",
    "delta": "delta",
    "delay_resolution": "delay resolution",
    "layers": "layers",
    "planners": "planners",
    "grid": "grid size",
}


def metric_label(name: str) -> tuple[str, str]:
    """``"table2/swp/normalized_cost"`` -> ``("Table II mean normalized cost", "SWP")`` (planner "" for scalars)."""
    from spikenav.report.sections import planner_label

    parts = name.split("/")
    labels = {(e, m): lab for e, m, lab in PLANNER_METRICS + SCALAR_METRICS}
    if len(parts) == 3:
        return labels.get((parts[0], parts[2]), name), planner_label(parts[1])
    return labels.get((parts[0], parts[-1]), name), ""


def flatten(results: dict) -> dict[str, float]:
    """``{"table2/swp/normalized_cost": value, "training/mse_truth_last": value, ...}`` of one cell."""
    flat: dict[str, float] = {}
    for exp, metric, _ in PLANNER_METRICS:
        for planner, row in (results.get(exp) or {}).items():
            if isinstance(row, dict) and isinstance(row.get(metric), (int, float)):
                flat[f"{exp}/{planner}/{metric}"] = float(row[metric])
    for exp, metric, _ in SCALAR_METRICS:
        v = (results.get(exp) or {}).get(metric)
        if isinstance(v, (bool, int, float)):
            flat[f"{exp}/{metric}"] = float(v)
    return flat


def _label(v) -> str:
    return ",".join(v) if isinstance(v, list) else str(v)


def _interval(values: Sequence[float]) -> dict:
    m, lo, hi = confidence_interval(values, LEVEL)
    return {"mean": m, "low": lo, "high": hi, "n": int(np.sum(np.isfinite(np.asarray(values, float))))}


def summarize(cells: list[dict], axes: Sequence[str]) -> list[dict]:
    """Mean and 95% t interval of every metric over the seeds of each non-seed combination.

    Parameters
    ----------
    cells : list of dict
        ``{params, results}`` of finished cells.
    axes : sequence of str
        The SPEC's axes; ``seed`` is the replicate axis.

    Returns
    -------
    list of dict
        ``{params, metrics: {name: {mean, low, high, n}}}``, in first-seen order.
    """
    groups: dict[str, dict] = {}
    for cell in cells:
        params = {a: cell["params"][a] for a in axes if a != "seed" and a in cell["params"]}
        key = json.dumps(params, sort_keys=True)
        g = groups.setdefault(key, {"params": params, "values": {}})
        for name, v in flatten(cell["results"]).items():
            g["values"].setdefault(name, []).append(v)
    return [
        {"params": g["params"], "metrics": {n: _interval(v) for n, v in g["values"].items()}} for g in groups.values()
    ]


def axis_curves(cells: list[dict], axis: str, experiment: str, metric: str) -> tuple[list, dict]:
    """One metric against one axis.

    Parameters
    ----------
    cells : list of dict
    axis : str
    experiment, metric : str
        E.g. ``"table2"``, ``"normalized_cost"``.

    Returns
    -------
    (values, series)
        Axis values in first-seen order; series label (planner, or the metric) -> one
        ``{mean, low, high, n}`` per value, over every cell with that value.
    """
    values: list = []
    for c in cells:
        if c["params"].get(axis) not in values:
            values.append(c["params"].get(axis))
    series: dict[str, list] = {}
    for c in cells:
        flat = flatten(c["results"])
        for name, v in flat.items():
            parts = name.split("/")
            if parts[0] != experiment or parts[-1] != metric:
                continue
            label = parts[1] if len(parts) == 3 else metric
            series.setdefault(label, [[] for _ in values])[values.index(c["params"].get(axis))].append(v)
    return values, {k: [_interval(v) for v in per] for k, per in series.items()}


def plot_axis(axis: str, values: list, series: dict, title: str):
    """Mean with 95% CI error bars against the axis values, one line per series."""
    import matplotlib.pyplot as plt

    from spikenav.report.figures import PLANNER_COLORS
    from spikenav.report.sections import planner_label

    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    x = np.asarray(values, float) if numeric else np.arange(len(values), dtype=float)
    fig, ax = plt.subplots(figsize=(5.5, 3.6), constrained_layout=True)
    for k, (label, points) in enumerate(sorted(series.items())):
        m = np.array([p["mean"] for p in points], float)
        lo = np.array([p["low"] for p in points], float)
        hi = np.array([p["high"] for p in points], float)
        err = np.vstack([np.where(np.isfinite(lo), m - lo, 0.0), np.where(np.isfinite(hi), hi - m, 0.0)])
        shift = (k - (len(series) - 1) / 2) * 0.02 * (np.ptp(x) if len(x) > 1 and np.ptp(x) > 0 else 1.0)
        ax.errorbar(
            x + shift,
            m,
            yerr=err,
            marker="o",
            capsize=3,
            color=PLANNER_COLORS.get(label),
            label=planner_label(label) if label in PLANNER_COLORS or label.startswith(("swp", "astar")) else label,
        )
    if not numeric:
        ax.set_xticks(x, [_label(v) for v in values], rotation=15, fontsize=8)
    ax.set_xlabel(AXIS_NAMES.get(axis, axis))
    ax.set_title(title, fontsize=10)
    if len(series) > 1:
        ax.legend(fontsize=8)
    return fig


def build_sweep_report(out: str | Path, cells: list[dict], axes: Sequence[str], settings: dict | None = None) -> Path:
    """Write ``out/report.html`` (+ ``out/figures/*.png``) summarising a sweep's finished cells.

    Parameters
    ----------
    out : sweep directory.
    cells : finished cells, ``{params, results}`` (e.g. :meth:`SweepStore.cells`).
    axes : the SPEC's axis names, in order.
    settings : shown at the top of the report.

    Returns
    -------
    Path
        The report file.
    """
    from spikenav._util.atomic import write_bytes_atomic
    from spikenav.report.figures import png_bytes
    from spikenav.report.html import Report

    out = Path(out)
    report = Report("Sweep summary", settings={"cells": len(cells), "axes": ", ".join(axes), **(settings or {})})
    rows = []
    for group in summarize(cells, axes):
        params = {AXIS_NAMES.get(a, a): _label(v) for a, v in group["params"].items()}
        for name, ci in group["metrics"].items():
            what, planner = metric_label(name)
            rows.append(
                {
                    **params,
                    "metric": what,
                    "planner": planner,
                    "mean": ci["mean"],
                    "95% interval": f"[{ci['low']:.3f}, {ci['high']:.3f}]" if np.isfinite(ci["low"]) else "\u2014",
                    "seeds": ci["n"],
                }
            )
    report.add_table(
        "Mean [95% t confidence interval] over seeds, per combination of the other axes",
        rows,
        digits=3,
        note="Seeds are the replicates; an interval needs at least two seeds.",
    )
    k = 0
    for axis in axes:
        if axis == "seed" or len({json.dumps(c["params"].get(axis)) for c in cells}) < 2:
            continue
        report.add_heading(f"Across {axis}")
        for exp, metric, label in PLANNER_METRICS + SCALAR_METRICS:
            values, series = axis_curves(cells, axis, exp, metric)
            if not series:
                continue
            k += 1
            fig = plot_axis(axis, values, series, label)
            write_bytes_atomic(
                out / "figures" / f"sweep_{k:02d}_{axis}_{exp}_{metric}.png", png_bytes(fig, close=False)
            )
            report.add_figure(
                f"{label} against {AXIS_NAMES.get(axis, axis)}: mean and 95% t interval over the cells with "
                "each value (seeds, pooled over the other axes).",
                fig,
            )
    return report.write(out / "report.html")
