"""The report's blocks for a run trained in the Aldrich twin: the twin beside the paper.

A run trained with ``--world aldrich`` is the one simulation whose numbers are on the paper's
scale: its learned map has the authors' waypoints and edges, its Table II uses the paper's
settings and the authors' normalisation (every edge's layer sum min-max rescaled over the map
to [1, 10]), and its Table I drives the paper's own 25 start/goal pairs. So these blocks put
twin and paper side by side, with the difference in percent and the issue's tolerance
(Table II 5 %, Table I 10 %); the other simulated tables of the report show no paper values.

:func:`twin_comparison` computes it (:func:`spikenav.paper.twin_check.compare_run`),
:func:`twin_extra` turns it into ``build_report(..., extra=...)`` blocks, and
:func:`twin_block` / :func:`layers_block` draw them; :func:`plot_twin_vs_paper` is the figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spikenav.report.html import Report

#: ``extra`` results of this kind are drawn by :func:`twin_block`, not by the simulation's blocks.
KIND = "twin-vs-paper"
TWIN_SOURCE = "simulation (Aldrich twin) beside the paper"
#: The issue's tolerance per table (percent of the paper's value).
TOLERANCE_PCT = {"II": 5.0, "I": 10.0}
METRICS = {"length_m": "length (m)", "normalized_cost": "normalized cost"}


def twin_comparison(run: str | Path, table1: bool = True) -> dict:
    """Layers, Table II and Table I of a twin run beside the paper (``compare_run``'s dict)."""
    from spikenav.paper.twin_check import compare_run

    return compare_run(run, table1=table1)


def twin_extra(comparison: dict) -> dict:
    """``build_report`` ``extra`` blocks: Table I and II side by side, the layers with Fig. 3."""
    out = {}
    for table, section in (("I", "table1"), ("II", "table2")):
        rows = [r for r in comparison["rows"] if r["table"] == table]
        if rows:
            out[section] = [(TWIN_SOURCE, {"kind": KIND, "table": table, "rows": rows})]
    if comparison.get("layers"):
        out["fig3"] = [(TWIN_SOURCE, {"kind": KIND, "layers": comparison["layers"]})]
    return out


def within(row: dict, table: str) -> bool | None:
    """Whether a row's twin value is within the table's tolerance of the paper's (None: unknown)."""
    d = row.get("diff_pct")
    return None if d is None else bool(abs(d) <= TOLERANCE_PCT[table])


def twin_block(report: Report, result: dict, source: str) -> None:
    """One twin-vs-paper block: a layers table (``result["layers"]``) or a Table I/II one."""
    if "layers" in result:
        layers_block(report, result["layers"], source)
        return
    table, rows = result["table"], result["rows"]
    tol = TOLERANCE_PCT[table]
    report.add_subsection(f"Table {table}: the Aldrich twin beside the paper")
    what = (
        "every ordered pair at grid distance >= 2 on the twin's learned map, with the paper's settings (SWP with "
        "the released trace-back, the released A*, the paper's Naive)"
        if table == "II"
        else "the paper's 25 start/goal pairs driven in the twin by each planner on its learned map"
    )
    report.add_meta(
        {
            "Source": f"{source}: {what}",
            "n": rows[0]["source"] if rows else None,
            "Paper's values": "beside the twin's, on the same scale: the same waypoints and edges, the normalized cost "
            "rescaled over the twin's own map exactly as the authors' over theirs",
            "Target": f"within {tol:g} % of the paper on every length and normalized cost",
        }
    )
    out = []
    for r in rows:
        ok = within(r, table)
        out.append(
            {
                "planner": r["planner"],
                "measure": METRICS.get(r["metric"], r["metric"]),
                "twin": r["twin"],
                "paper": r["paper"],
                "difference (%)": r["diff_pct"],
                f"within {tol:g} %": None if ok is None else ("yes" if ok else "no"),
            }
        )
    met = sum(1 for r in rows if within(r, table))
    report.add_table(f"Table {table}, Aldrich twin and paper: {met} of {len(rows)} values within {tol:g} %", out)
    report.add_figure(f"Table {table}: twin and paper side by side", plot_twin_vs_paper(rows, f"Table {table}"))


def layers_block(report: Report, layers: dict, source: str) -> None:
    """Pearson r of each learned layer of the twin run against the authors' learned layer."""
    report.add_subsection("The twin's learned layers against the authors'")
    report.add_meta(
        {
            "Source": f"{source}: the run's learned map and the authors' fixed_wgts.pkl, edge by edge",
            "n": f"{layers.get('edges_both')} edges both runs drove (a value off the initial delay 1)",
            "Target": "Pearson r >= 0.7 per layer",
        }
    )
    rows = [
        {
            "layer": k,
            "Pearson r": v["r"],
            "edges": v["n_edges"],
            "r >= 0.7": "yes" if v["r"] >= 0.7 else "no",
            "ceiling r": v.get("ceiling_r", float("nan")),
        }
        for k, v in layers.items()
        if isinstance(v, dict)
    ]
    report.add_table("Learned layers, twin against the authors' map", rows)
    report.add_text(
        "Ceiling r: the highest r that any map with one value for all edges into a waypoint can reach "
        "(the authors' layer against its own mean per waypoint). The text's E-prop rule moves every "
        "delay into a waypoint by the same step, so every map it learns is of that kind; where the "
        "ceiling is below 0.7, no twin learning by that rule can reach the target."
    )


def plot_twin_vs_paper(rows: list[dict], title: str):
    """Grouped bars, twin and paper, one panel per measure, each bar labelled with its value."""
    from spikenav.report.figures import plt

    metrics = [m for m in METRICS if any(r["metric"] == m for r in rows)]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.4), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        sel = [r for r in rows if r["metric"] == m]
        x = np.arange(len(sel))
        for k, (who, color) in enumerate((("twin", "tab:blue"), ("paper", "tab:grey"))):
            vals = [float(r[who]) for r in sel]
            bars = ax.bar(x + (k - 0.5) * 0.38, vals, 0.38, label=who, color=color)
            for b, v in zip(bars, vals):
                ax.annotate(f"{v:.2f}", (b.get_x() + b.get_width() / 2, v), ha="center", va="bottom", fontsize=8)
        ax.set_xticks(x, [r["planner"] for r in sel])
        ax.set_ylabel(METRICS[m])
        top = max(max(float(r["twin"]), float(r["paper"])) for r in sel)
        ax.set_ylim(0, top * 1.18)
        ax.set_title(f"{title}: {METRICS[m]}")
        ax.legend(loc="lower right")
    fig.tight_layout()
    return fig
