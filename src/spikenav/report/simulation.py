"""The simulation report: the paper's story told with a run in the simulated park.

Writes ``OUT/index.html`` (self-contained) and the figures as files in ``OUT/figures/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..layers import STANDARD_LAYERS
from .figures import (PATH_COLORS, animate_wave, plot_adaptation, plot_cost_vs_distance, plot_costmap,
                      plot_learned_vs_true, plot_learning_curve, save_png)
from .html import Report
from ..paper import LABELS



def _fmt_p(p):
    return None if p is None else float(p)


def table1_rows(table1: dict, paper: dict) -> list[dict]:
    rows = []
    for key, r in table1.items():
        pub = paper.get(key, {})
        rows.append({
            "planner": LABELS.get(key, key), "n": r["n"], "timeouts": r.get("timeouts"),
            "length (m)": r["length_m"], "paper length": pub.get("length_m"),
            "normalized cost": r["normalized_cost"], "paper cost": pub.get("normalized_cost"),
            "charge (A s)": r["charge_As"], "mean current (A)": r["mean_current_A"],
            "obstacles (%)": r["obstacle_pct"], "paper obstacles": pub.get("obstacle_pct"),
            "slope (deg)": r["slope_deg"], "paper slope": pub.get("slope_deg"),
            "p (cost, vs SWP)": _fmt_p(r.get("p_value")),
        })
    return rows


def table2_rows(table2: dict, paper: dict) -> list[dict]:
    rows = []
    for key, r in table2.items():
        if key.startswith("_") or not isinstance(r, dict):
            continue
        pub = paper.get(key, {})
        rows.append({"planner": LABELS.get(key, key), "n": r.get("n"), "length (m)": r.get("length_m"),
                     "paper length": pub.get("length_m"), "normalized cost": r.get("normalized_cost"),
                     "paper cost": pub.get("normalized_cost"), "p (cost, vs SWP)": _fmt_p(r.get("p_value"))})
    return rows


def diverse_route(model, n_candidates: int = 300, min_grid_distance: int = 8, seed: int = 0) -> tuple:
    """A long route on which the current-, obstacle- and slope-minimising SWP paths differ most.

    Fig. 3 is about how the choice of cost changes the path; a route where all three agree
    shows nothing, so the candidates are scored by how many waypoints the three paths do not
    share (ties: the longer route).
    """
    g = model.graph
    rng = np.random.default_rng(seed)
    best, best_score = None, (-1, -1)
    planners = [model.planner("swp", [layer]) for layer in ("current", "obstacle", "slope")]
    for _ in range(n_candidates):
        s, t = (int(v) for v in rng.integers(g.n_nodes, size=2))
        if int(g.grid_distance(s, t)) < min_grid_distance:
            continue
        try:
            paths = [set(p.plan_nodes(s, t).tolist()) for p in planners]
        except Exception:  # unreachable pair
            continue
        score = (len(set.union(*paths)) - len(set.intersection(*paths)), int(g.grid_distance(s, t)))
        if score > best_score:
            best, best_score = (g.cell(s), g.cell(t)), score
    if best is None:
        from ..reproduce.figures import farthest_pair

        return farthest_pair(g)
    return best


def _table2_reading(t2: dict) -> str:
    """One paragraph saying what Table II shows, from its numbers."""
    opt = t2["dijkstra"]["normalized_cost"]

    def gap(key):
        return 100.0 * (t2[key]["normalized_cost"] - opt) / opt

    parts = [f"The SWP's paths cost {gap('swp'):.1f}% more than the optimum (Dijkstra on the float costs): its delays are "
             "the costs rounded to integers."]
    if "swp_res10" in t2:
        parts.append(f"At delay resolution 10 the gap is {gap('swp_res10'):.2f}%.")
    parts.append(f"A* with the paper's Euclidean heuristic, implemented correctly, is {gap('astar'):.1f}% above the optimum"
                 + (f"; the released A* (which adds the parent's heuristic to every child's cost) {gap('astar_legacy'):.1f}%."
                    if "astar_legacy" in t2 else "."))
    parts.append(f"RRT* is {gap('rrtstar'):.1f}% and the cost-blind naive route {gap('naive'):.1f}% above it.")
    return " ".join(parts)


def build_report(out: Path, results: dict, full: dict) -> Path:
    """Figures + HTML for one evaluated run; returns the HTML path."""
    from ..agent import load_truth
    from ..reproduce.figures import fig3_paths
    from ..reproduce.table2 import fig6_curves

    out = Path(out)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    model, run = full["model"], Path(full["run"])
    g = model.graph
    learned = model.costmap(STANDARD_LAYERS).values
    truth = load_truth(run)
    s = results["settings"]
    report = Report("spikenav: learning and planning in the simulated park", settings={
        "world": s["world"], "seed": s["seed"], "trials": s["trials"], "layers": ", ".join(s["layers"]),
        "Table I routes": s["routes"], "run": s["run"],
        "training": f"{results['training']['trials']} trials, {results['training']['timeouts']} timeouts, "
                    f"{results['training']['sim_hours']:.2f} h simulated",
    })
    report.add_text(
        "The robot learned per-edge cost layers (current, obstacle, slope, blocked) online with E-prop while the Spiking "
        "Wavefront Planner planned every trial. Tables compare planners on the learned map, with the paper's published "
        "numbers beside ours (the paper's come from the real park; ours from the simulated one, so they agree in kind, "
        "not in value).", heading="Overview")

    # Fig. 3: the learned map and single-cost paths.
    start, goal = diverse_route(model)
    info = fig3_paths(model, start, goal, readout="causal")
    paths = [(f"min {k}", [tuple(c) for c in v["path"]], PATH_COLORS[k]) for k, v in info["paths"].items()]
    report.add_heading("Learned cost map (Fig. 3)")
    report.add_figure(f"Combined learned cost map; SWP paths {start} -> {goal} minimising current (green), obstacles (red), "
                      "slope (blue).", save_png(plot_costmap(g, learned, paths, "learned combined cost map",
                                                              label="mean incoming combined cost"), figdir / "fig3_costmap.png"))
    # Raw layer means, not the rescaled combination: rescaling each map by its own extremes
    # (the truth has blocked = 10 at benches) would put the two on different scales.
    learned_mean = np.mean([model.layers[k] for k in STANDARD_LAYERS], axis=0)
    truth_mean = np.mean([truth[k] for k in STANDARD_LAYERS], axis=0)
    report.add_figure("Learned (left) and true (right) cost maps: the mean of the current, obstacle, slope and blocked "
                      "layers per edge, on one colour scale. Edges never driven keep the initial cost 1.",
                      save_png(plot_learned_vs_true(g, learned_mean, truth_mean, ("learned", "world truth")),
                               figdir / "learned_vs_true.png"))
    gif = animate_wave(g, model.plan(start, goal, readout="causal").first_spike, model.plan(start, goal).nodes,
                       figdir / "wave.gif")
    report.add_figure("The spike wave spreading from the start and the path traced back.", gif)

    # Fig. 4
    lc = results["learning"]
    report.add_heading("Learning curve (Fig. 4)")
    report.add_figure("MSE of the combined map after each trial against the final map.",
                      save_png(plot_learning_curve(lc["trials"], lc["mse_final"], "MSE vs final map"), figdir / "fig4_learning.png"))
    report.add_figure("MSE of the learned layers against the world's truth after each trial.",
                      save_png(plot_learning_curve(lc["trials"], lc["mse_truth"], "MSE vs world truth"),
                               figdir / "fig4_learning_truth.png"))

    # Table II and Fig. 6
    report.add_table("Table II: all ordered pairs at grid distance >= 2 on the learned map",
                     table2_rows(results["table2"], results["paper"]["table2"]),
                     note="p: paired two-sided t-test of the per-pair normalized cost against the SWP, Bonferroni-corrected.")
    report.add_text(_table2_reading(results["table2"]))
    curves = fig6_curves(full["table2"])
    if curves:
        report.add_figure("Mean normalized cost of pairs at least x apart (x = naive shortest length), 99% CI bands (Fig. 6).",
                          save_png(plot_cost_vs_distance(curves, labels=LABELS), figdir / "fig6_cost_vs_distance.png"))

    # Table I
    report.add_table("Table I (simulation): routes driven in the park by each planner",
                     table1_rows(results["table1"], results["paper"]["table1"]),
                     note="Charge and mean current are physical (A s, A); the paper's 'current drawn' column was time / mean "
                          "current (see the reproduction report). p: paired t-test on normalized cost vs SWP, Bonferroni.")

    # Fig. 5
    ad = full["adaptation"]
    deltas = [np.asarray(c["per_edge"]) for c in ad["changes"]]
    report.add_heading("Adaptation (Fig. 5)")
    report.add_figure(
        f"Obstacle placed at {tuple(ad['obstacle'])} on the learned route {tuple(ad['start'])} -> {tuple(ad['goal'])}: planned "
        "paths after 0 (red), 1 (blue) and 2 (green) updates; below, the per-edge change of the combined map per update.",
        save_png(plot_adaptation(g, learned, [[tuple(c) for c in p] for p in ad["paths"]], deltas,
                                 obstacle=tuple(ad["obstacle"])), figdir / "fig5_adaptation.png"))
    report.add_table("Adaptation paths", [
        {"updates": k, "path": " ".join(f"({r},{c})" for r, c in p), "avoids obstacle": av}
        for k, (p, av) in enumerate(zip(ad["paths"], ad["avoids_obstacle"]))])
    if full.get("authors"):
        _authors_section(report, full["authors"], figdir)
    return report.write(out / "index.html")


def _authors_section(report: Report, authors: dict, figdir: Path) -> None:
    """The paper's tables and figures recomputed from the authors' released robot data."""
    from ..commands.reproduce import table1_rows as real_table1_rows
    from ..reproduce.figures import fig3, fig3_paths
    from ..reproduce.table2 import fig6_curves, rows_beside_paper

    model = authors["model"]
    report.add_heading("Reproduction from the authors' robot data (Aldrich Park)")
    where = "; ".join(f"{k}: {v['source']} ({v['path']})" for k, v in authors.get("sources", {}).items())
    report.add_text(f"The same code run on the networks and route logs the authors released ({where or 'given files'}). "
                    "Table II uses the paper's settings: the SWP with the released (legacy) trace-back, A* and Naive as "
                    "the released A* ran them; the corrected planners and the optimum are listed below them.")
    report.add_table("Table II from fixed_wgts.pkl (ours beside the paper's)", rows_beside_paper(authors["table2"]))
    curves = fig6_curves(authors["table2"])
    if curves:
        keep = {k: v for k, v in curves.items() if k in ("swp", "astar", "rrtstar", "naive", "dijkstra")}
        report.add_figure("Fig. 6 from the real map: mean normalized cost of pairs at least x apart, 99% CI bands.",
                          save_png(plot_cost_vs_distance(keep, labels=LABELS), figdir / "real_fig6.png"))
    info = fig3_paths(model, readout="legacy")
    report.add_figure("Fig. 3 from the real map: combined costs at the waypoints' GPS positions; SWP paths minimising "
                      "current (green), obstacles (red), slope (blue).", save_png(fig3(model, info), figdir / "real_fig3.png"))
    if authors.get("table1"):
        meta = authors["table1"].get("_meta", {})
        report.add_table("Table I from the released route logs", real_table1_rows(authors["table1"]),
                         note=f"{authors['table1']['swp']['n']} start/goal pair(s) driven by all three planners; "
                              f"{len(meta.get('skipped', []))} log(s) skipped. 'Current drawn (paper formula)' is time / mean "
                              "current, as the released analysis computed it; mean current and charge are the physical values.")
    ad = authors.get("adaptation")
    if ad:
        import numpy as np

        deltas = [np.asarray(c["delta"]) for c in ad["changes"]]
        values = model.costmap(ad["layers"]).values
        report.add_figure(f"Fig. 5 from the released networks: route {tuple(ad['start'])} -> {tuple(ad['goal'])} planned on "
                          "chkpt.pkl (red), trial1.pkl (blue), trial2.pkl (green); below, the per-edge changes.",
                          save_png(plot_adaptation(model.graph, values, [[tuple(c) for c in n["path"]] for n in ad["networks"]],
                                                   deltas), figdir / "real_fig5.png"))
