"""The report's blocks, one per result of the paper and per source of numbers.

Every block takes the *source* of its numbers as a parameter (a label such as
``"simulation (park)"``, ``"simulation (twin)"``, ``"authors' data (../shared)"`` or
``"authors' data (fetched)"``) and says, in a box above it: the source, n, the paper's value
(only where the scale is the same: numbers computed from the authors' own map and logs; a
simulated world has its own costs) and the statistics used. Planner labels say which A* is
meant: ``A* (released code)`` (the paper's, which adds the parent's priority to each child's
cost) or ``A* (correct)``.

Blocks: :func:`table1_block` (rows ``{planner: row}`` as from
:func:`spikenav.paper.table1_sim.drive_routes`, or the authors' reproduction),
:func:`table2_block` (rows as from :func:`spikenav.paper.evaluation.evaluate_pairs`),
:func:`fig3_block`, :func:`fig4_block`, :func:`fig5_block`, :func:`fig6_block`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from spikenav.paper import published as paper
from spikenav.report.figures import (
    PATH_COLORS,
    plot_adaptation,
    plot_cost_vs_distance,
    plot_costmap,
    plot_learned_vs_true,
    plot_learning_curve,
    same_paths_note,
)
from spikenav.report.html import PValue, Report

SIM_PARK = "simulation (park)"

#: Human names of planner rows, by (row key, planner that produced it).
_NAMES = {
    "swp": "SWP",
    "swp_causal": "SWP, causal readout",
    "swp_res10": "SWP, delay resolution 10",
    "astar_legacy": "A* (released code)",
    "astar_textbook": "A* (correct)",
    "astar_admissible": "A* (admissible)",
    "rrtstar": "RRT*",
    "dijkstra": "Dijkstra (optimum)",
    "dstar_lite": "D* Lite",
    "naive_shortest": "Naive (shortest route)",
}


def same_scale(source: str) -> bool:
    """True when numbers from ``source`` are on the paper's scale (the authors' own map and logs)."""
    return source.startswith("authors' data")


def planner_label(key: str, row: dict | None = None) -> str:
    """``"A* (released code)"`` vs ``"A* (correct)"`` etc., from the row's planner when it has one."""
    planner = (row or {}).get("planner", key)
    if key == "astar":
        return "A* (released code)" if planner == "astar_legacy" else "A* (correct)"
    if key == "naive":
        return "Naive (released A* on the untrained map)" if planner == "astar_legacy" else "Naive (shortest route)"
    return _NAMES.get(key, paper.LABELS.get(key, key))


def planner_rows(result: dict) -> dict:
    """The planners' rows of an evaluation result (every entry but ``_meta`` and the like)."""
    return {k: v for k, v in result.items() if not k.startswith("_") and isinstance(v, dict)}


def bonferroni_note(result: dict) -> str:
    """How the result's p-values were tested, with a ``{}`` for what was paired (pairs, routes)."""
    k = max(len(planner_rows(result)) - 1, 1)
    return f"two-sided paired t-test against the SWP on the same {{}}, Bonferroni-corrected over {k} planners"


# ---------------------------------------------------------------------- Table I
def table1_block(report: Report, result: dict, source: str, *, routes_note: str | None = None) -> None:
    """Table I (routes driven by every planner) from ``source``."""
    rows = planner_rows(result)
    n = max((r.get("n", 0) for r in rows.values()), default=0)
    report.add_subsection(f"Table I from {source}")
    authors = same_scale(source)
    report.add_meta(
        {
            "Source": source
            + (
                ": the route logs the authors' robot drove"
                if authors
                else ": routes driven by the simulated robot with each planner, on the learned map"
            ),
            "n": f"{n} start/goal pair(s) driven by every planner (the paper: {paper.TABLE1_N_ROUTES} routes)",
            "Paper's values": "beside ours (the same map and robot logs)"
            if authors
            else "not shown: the paper's come from the real park, its costs on another scale",
            "Statistics": "mean over routes; p: "
            + ((result.get("_meta") or {}).get("settings", {}).get("test") or bonferroni_note(result).format("routes"))
            + ("; with n = 1 no test is possible" if n < 2 else ""),
        }
    )
    if authors:
        from spikenav.paper.table1_authors import T1_COLUMNS

        out = []
        for m, label in T1_COLUMNS:
            row: dict[str, Any] = {"measure": label}
            for k in ("swp", "astar", "rrtstar"):
                if k not in rows:
                    continue
                name = (
                    "SWP (authors')"
                    if k == "swp"
                    else planner_label(k, {"planner": "astar_legacy"} if k == "astar" else rows[k])
                )
                row[name] = rows[k].get(m)
                row[f"{name}, paper"] = paper.TABLE1.get(k, {}).get(m)
                if k != "swp":
                    p = (rows[k].get("p_values") or {}).get(m)
                    row[f"p, {name}"] = None if p is None else PValue(p)
            out.append(row)
        report.add_table(
            f"Table I: ours (n = {n}) beside the paper's (n = {paper.TABLE1_N_ROUTES})",
            out,
            note=routes_note
            or "'Current drawn (paper formula)' is time / mean current, as the released "
            "analysis computed it; mean current and charge are the physical values. "
            "A* here is the released code the robot ran.",
        )
        return
    out = [
        {
            "planner": planner_label(k, r),
            "routes": r.get("n"),
            "timeouts": r.get("timeouts"),
            "length (m)": r.get("length_m"),
            "normalized cost": r.get("normalized_cost"),
            "charge (A s)": r.get("charge_As"),
            "mean current (A)": r.get("mean_current_A"),
            "obstacles (%)": r.get("obstacle_pct"),
            "slope (deg)": r.get("slope_deg"),
            "p (cost vs SWP)": None if r.get("p_value") is None else PValue(r["p_value"]),
        }
        for k, r in rows.items()
    ]
    report.add_table(f"Table I, {source}: means over {n} routes", out, note=routes_note)


# ---------------------------------------------------------------------- Table II
def cost_pvalue(row: dict[str, Any]) -> PValue | None:
    """A planner row's p-value of the normalized cost against the SWP (``p_value`` is that p, or
    per column), None when there is none.
    """
    p = row.get("p_value")
    if isinstance(p, dict):
        p = p.get("normalized_cost")
    return None if p is None else PValue(p)


def table2_block(report: Report, result: dict, source: str, *, reading: str | None = None) -> None:
    """Table II (every ordered pair at grid distance >= 2) from ``source``."""
    rows = planner_rows(result)
    n = max((r.get("n", 0) or 0 for r in rows.values()), default=0)
    authors = same_scale(source)
    report.add_subsection(f"Table II from {source}")
    report.add_meta(
        {
            "Source": source
            + (": the network the authors learned (fixed_wgts.pkl)" if authors else ": the learned map"),
            "n": f"{n} ordered start/goal pairs at grid distance >= 2 (the paper: {paper.TABLE2_N_PAIRS})",
            "Paper's values": "beside ours (the same map, so the same cost scale)"
            if authors
            else "not shown: the paper's costs are on its own learned map's scale",
            "Statistics": "means over pairs; p: "
            + bonferroni_note(result).format("pairs")
            + " (p below 1e-300 underflows and is written < 1e-300)",
        }
    )
    out = []
    for k, r in rows.items():
        row: dict[str, Any] = {"planner": planner_label(k, r), "pairs": r.get("n"), "length (m)": r.get("length_m")}
        if authors:
            row["length (m), paper"] = paper.TABLE2.get(k, {}).get("length_m")
        row["normalized cost"] = r.get("normalized_cost")
        if authors:
            row["normalized cost, paper"] = paper.TABLE2.get(k, {}).get("normalized_cost")
        row["p (cost vs SWP)"] = cost_pvalue(r)
        out.append(row)
    report.add_table(f"Table II, {source}: means over {n} pairs", out)
    if reading:
        report.add_text(reading)


# ---------------------------------------------------------------------- Fig. 3
def fig3_block(
    report: Report,
    model,
    source: str,
    start,
    goal,
    readout: str = "causal",
    truth: dict | None = None,
    grey=None,
    figdir: Path | None = None,
) -> None:
    """Fig. 3: the combined cost map with the paths minimising each single cost, the wave of one plan."""
    from spikenav.core.layers import STANDARD_LAYERS
    from spikenav.paper.figures import fig3_paths
    from spikenav.report.wave import add_wave

    g = model.graph
    chosen = [n for n in STANDARD_LAYERS if n in model.layers] or list(model.layers.names)
    info = fig3_paths(model, start, goal, readout=readout)
    paths = [(f"min {k}", [tuple(c) for c in v["path"]], PATH_COLORS[k]) for k, v in info["paths"].items()]
    report.add_subsection(f"Fig. 3 from {source}")
    report.add_meta(
        {
            "Source": source,
            "n": f"{g.n_nodes} waypoints, {g.n_edges} directed edges; one route {start} -> {goal}",
            "Statistics": "none (a map and three paths)",
            "Readout": readout,
        }
    )
    report.add_figure(
        f"Combined cost map ({' + '.join(chosen)}, rescaled to 1-10) and the SWP paths {start} -> {goal} "
        "minimising current (green), obstacles (red) and slope (blue). Each half segment is the cost of "
        "driving into the waypoint it touches; grey edges were never driven.",
        plot_costmap(g, model.costmap(chosen).values, paths, f"cost map and single-cost paths ({source})", grey=grey),
    )
    if truth is not None:
        learned_mean = np.mean([model.layers[k] for k in chosen], axis=0)
        truth_mean = np.mean([truth[k] for k in chosen], axis=0)
        report.add_figure(
            "Learned (left) and true (right) costs: the mean of the raw layers per edge (not rescaled, "
            "so both share one scale); never-driven edges keep the initial cost 1 and are grey.",
            plot_learned_vs_true(g, learned_mean, truth_mean, ("learned", "world truth"), grey=grey),
        )
    r = model.plan(start, goal, layers=chosen, readout=readout)
    add_wave(
        report,
        g,
        r.first_spike,
        r.nodes,
        f"The spike wave of the SWP from {start} (white circle) to {goal} (gold star) on the combined map: each "
        f"waypoint turns from grey to its first-spike time's colour when the wave reaches it; the green path is "
        f"read back when the goal fires at t = {int(r.first_spike[r.nodes[-1]])} steps. Press Play or drag the slider.",
        title=f"spike wave ({source})",
    )


# ---------------------------------------------------------------------- Fig. 4
def fig4_block(report: Report, learning: dict | None, source: str) -> None:
    """Fig. 4: the learning curve (errors after each trial)."""
    report.add_subsection(f"Fig. 4 from {source}")
    if not learning or not learning.get("trials"):
        report.add_meta({"Source": source, "n": "no per-trial networks in this source: nothing to plot"})
        return
    n = len(learning["trials"])
    report.add_meta(
        {
            "Source": source,
            "n": f"{n} maps (the untrained one and one after each trial)",
            "Paper's values": "the paper shows a curve, no numbers",
            "Statistics": "mean squared error over edges (and layers)",
        }
    )
    report.add_figure(
        "Mean squared error of the combined map (current+obstacle+slope+blocked, rescaled) after each "
        "trial against the final map: how fast the map settles (the paper's Fig. 4).",
        plot_learning_curve(
            learning["trials"], learning["mse_final"], "combined map against the final map", "MSE against the final map"
        ),
    )
    if learning.get("mse_truth"):
        report.add_figure(
            "Mean squared error of the learned raw layers against the world's true expected costs after "
            "each trial: how close learning gets to the truth (simulation only).",
            plot_learning_curve(
                learning["trials"],
                learning["mse_truth"],
                "learned layers against the truth",
                "MSE against the world's truth",
            ),
        )


# ---------------------------------------------------------------------- Fig. 5
def fig5_block(
    report: Report, graph, values, paths, deltas, source: str, labels=None, obstacle=None, grey=None, what: str = ""
) -> None:
    """Fig. 5: adaptation (paths after each update, the per-edge changes)."""
    report.add_subsection(f"Fig. 5 from {source}")
    labels = list(labels or [f"after {k} update{'s' if k != 1 else ''}" for k in range(len(paths))])
    notes = same_paths_note(paths, labels)
    report.add_meta(
        {
            "Source": source + (f": {what}" if what else ""),
            "n": f"one route, {len(deltas)} update(s)",
            "Statistics": "none (paths and per-edge changes)",
            "Hidden paths": "; ".join(f"'{labels[k]}' is {v} and lies under it" for k, v in notes.items()) or None,
        }
    )
    report.add_figure(
        "Top: the planned paths "
        + ", ".join(f"{lab} ({c})" for lab, c in zip(labels, ("red", "blue", "green")))
        + (" with the obstacle (black X)" if obstacle is not None else "")
        + " over the cost map before the "
        "updates. Bottom: the change of each edge's combined cost per update (red: dearer, blue: cheaper)."
        + ("" if not notes else " " + "; ".join(f"The path {labels[k]} is {v}." for k, v in notes.items())),
        plot_adaptation(graph, values, paths, deltas, labels=labels, obstacle=obstacle, grey=grey),
    )


# ---------------------------------------------------------------------- Fig. 6
def fig6_block(report: Report, result: dict, source: str, keep=None) -> None:
    """Fig. 6: mean cost of the pairs at least x apart, 99% CI bands."""
    from spikenav.paper.table2_authors import fig6_curves

    report.add_subsection(f"Fig. 6 from {source}")
    curves = fig6_curves(result)
    if keep:
        curves = {k: v for k, v in curves.items() if k in keep}
    if not curves:
        report.add_meta({"Source": source, "n": "no per-pair results: nothing to plot"})
        return
    rows = planner_rows(result)
    n = max((r.get("n", 0) or 0 for r in rows.values()), default=0)
    report.add_meta(
        {
            "Source": source,
            "n": f"{n} pairs (fewer at the right: only pairs at least x apart)",
            "Statistics": "mean and 99% Student-t confidence band over the pairs at least x apart "
            "(x = the naive shortest route's length)",
        }
    )
    labels = {k: planner_label(k, rows.get(k)) for k in curves}
    report.add_figure(
        "Mean normalized cost of the pairs whose shortest route is at least x long, with 99% confidence "
        "bands (the paper's Fig. 6).",
        plot_cost_vs_distance(curves, title=f"cost vs distance ({source})", labels=labels),
    )
