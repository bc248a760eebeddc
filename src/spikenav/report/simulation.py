"""The demo report: the paper's results in the paper's order, from each source of numbers.

Sections: Table I, Table II, Fig. 3, Fig. 4, Fig. 5, Fig. 6. Each holds one block per source
(:mod:`.sections`): the simulated park's run and, when present, the authors' released data;
``extra`` adds blocks from other sources (e.g. a twin world) without changing this module.
Writes ``OUT/index.html`` (self-contained: inline SVG, no network; works from ``file://``) and
every figure as a standalone SVG file in ``OUT/figures/``.
"""

from __future__ import annotations

import json
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spikenav.core.layers import STANDARD_LAYERS
from spikenav.report.html import Report
from spikenav.report.mapplot import never_driven
from spikenav.report.sections import (
    SIM_PARK,
    fig3_block,
    fig4_block,
    fig5_block,
    fig6_block,
    planner_label,
    table1_block,
    table2_block,
)
from spikenav.runs.folder import load_truth

#: Order of the sections (the paper's).
SECTIONS = (
    ("table1", "Table I: routes driven by each planner"),
    ("table2", "Table II: every pair of waypoints"),
    ("fig3", "Fig. 3: the learned cost map and single-cost paths"),
    ("fig4", "Fig. 4: learning curve"),
    ("fig5", "Fig. 5: adaptation to a new obstacle"),
    ("fig6", "Fig. 6: cost against distance"),
)


def git_commit() -> str:
    """The source checkout's commit (``+dirty`` with local changes), or ``unknown``."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True, timeout=10
        )
        if rev.returncode != 0:
            return "unknown (not a git checkout)"
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        return rev.stdout.strip() + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"


def authors_source(path) -> str:
    """``"authors' data (../shared)"`` for the shared folder beside the checkout, else ``"authors' data (fetched)"``."""
    from spikenav.formats.authors.data import shared_dir

    try:
        Path(path).resolve().relative_to(shared_dir().resolve())
        return "authors' data (../shared)"
    except (ValueError, OSError):
        return "authors' data (fetched)"


def authors_label(authors: dict) -> str:
    """The source label of the authors' data blocks.

    ``authors["source"]`` when given; else from ``authors["sources"]`` (``{item: {path, source:
    "fetched"|"shared"}}``, as :func:`spikenav.formats.authors.data.sources` reports them): any fetched item
    makes it ``"authors' data (fetched)"``; else from ``authors["path"]`` or, failing that,
    :func:`spikenav.formats.authors.data.aldrich_dir`.
    """
    if authors.get("source"):
        return str(authors["source"])
    kinds = {str(v.get("source")) for v in (authors.get("sources") or {}).values() if isinstance(v, dict)}
    if "fetched" in kinds:
        return "authors' data (fetched)"
    if kinds == {"shared"}:
        return "authors' data (../shared)"
    path = authors.get("path")
    if not path:
        try:
            from spikenav.formats.authors.data import aldrich_dir

            path = aldrich_dir() or ""
        except ImportError:
            path = ""
    return authors_source(path)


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
        from spikenav.paper.figures import farthest_pair

        return farthest_pair(g)
    return best


def table2_reading(t2: dict) -> str:
    """One paragraph saying what Table II shows, from its numbers."""
    if "dijkstra" not in t2:
        return ""
    opt = t2["dijkstra"]["normalized_cost"]

    def gap(key):
        return 100.0 * (t2[key]["normalized_cost"] - opt) / opt

    parts = [
        f"The SWP's paths cost {gap('swp'):.1f}% more than the optimum (Dijkstra on the float costs): its delays are "
        "the costs rounded to integers."
    ]
    if "swp_res10" in t2:
        parts.append(f"At delay resolution 10 the gap is {gap('swp_res10'):.2f}%.")
    if "astar" in t2:
        parts.append(
            f"{planner_label('astar', t2['astar'])} with the paper's Euclidean heuristic is {gap('astar'):.1f}% "
            "above the optimum"
            + (
                f"; A* (released code), which adds the parent's heuristic to every child's "
                f"cost, {gap('astar_legacy'):.1f}%."
                if "astar_legacy" in t2
                else "."
            )
        )
    if "rrtstar" in t2 and "naive" in t2:
        parts.append(f"RRT* is {gap('rrtstar'):.1f}% and the cost-blind naive route {gap('naive'):.1f}% above it.")
    return " ".join(parts)


def _g(v):
    return None if v is None else f"{v:g}"


def _settings(results: dict, run: Path, authors: dict | None) -> dict:
    from spikenav._version import __version__

    s = results["settings"]
    cfg = {}
    if (run / "config.json").is_file():
        cfg = json.loads((run / "config.json").read_text()).get("config", {})
    out = {
        "world": s["world"],
        "seed (one seed drives the run)": s["seed"],
        "trials": s["trials"],
        "tau (eligibility time constant, steps)": _g(cfg.get("tau")),
        "delta (learning rate)": _g(cfg.get("delta")),
        "layers": ", ".join(s["layers"]),
        "Table I routes": s["routes"],
        "Table II pairs": f"every ordered pair at grid distance >= {s.get('table2_min_grid_distance', 2)}",
        "run": s["run"],
        "spikenav version": __version__,
        "git commit": git_commit(),
        "training": f"{results['training']['trials']} trials, {results['training']['timeouts']} timeouts, "
        f"{results['training']['sim_hours']:.2f} h simulated",
    }
    if authors is not None:
        meta = authors["table2"].get("_meta", {})
        where = "; ".join(
            f"{k}: {v.get('source')} ({v.get('path')})"
            for k, v in (authors.get("sources") or {}).items()
            if isinstance(v, dict)
        ) or str(authors.get("path") or authors_label(authors))
        out["authors' data"] = f"{where} (RRT* seeds: {meta.get('rrt_seeds')}, readout {meta.get('readout')})"
    return out


#: The source label of a simulated world's blocks.
SIM_WORLDS = {"park": SIM_PARK, "aldrich": "simulation (Aldrich twin)", "mujoco": "simulation (MuJoCo)"}


def sim_source(results: dict) -> str:
    """``"simulation (park)"``, ``"simulation (Aldrich twin)"``, ... from the run's world."""
    world = str((results.get("settings") or {}).get("world", "park"))
    return SIM_WORLDS.get(world, f"simulation ({world})")


_BLOCKS: dict[str, Callable[..., None]] = {"table1": table1_block, "table2": table2_block, "fig6": fig6_block}


def _extra_block(report: Report, key: str, source: str, result: Any) -> None:
    if isinstance(result, dict) and result.get("kind") == "twin-vs-paper":
        from spikenav.report.twin import twin_block

        twin_block(report, result, source)
        return
    _BLOCKS[key](report, result, source)


@dataclass
class _Sections:
    """What the sections draw from: the run's results and model, and the authors' data when given."""

    report: Report
    results: dict[str, Any]
    full: dict[str, Any]
    sim: str
    authors: dict[str, Any] | None
    a_src: str
    truth: Any
    grey: Any

    def table1(self) -> None:
        table1_block(
            self.report,
            self.full["table1"],
            self.sim,
            routes_note="Charge and mean current are physical (A s, A). A* (correct) is the textbook A* with "
            "the paper's Euclidean heuristic; Dijkstra and D* Lite are optimal on the same costs.",
        )
        if self.authors and self.authors.get("table1"):
            meta = self.authors["table1"].get("_meta", {})
            table1_block(
                self.report,
                self.authors["table1"],
                self.a_src,
                routes_note=f"{len(meta.get('skipped', []))} log(s) skipped. 'Current drawn (paper formula)' "
                "is time / mean current, as the released analysis computed it; mean current and "
                "charge are the physical values. A* is the released code the robot ran.",
            )

    def table2(self) -> None:
        table2_block(self.report, self.full["table2"], self.sim, reading=table2_reading(self.results["table2"]))
        if self.authors:
            table2_block(
                self.report,
                self.authors["table2"],
                self.a_src,
                reading="The paper's settings: the SWP with the released (legacy) trace-back, A* and Naive "
                "as the released A* ran them; the corrected planners and the optimum below them.",
            )

    def fig3(self) -> None:
        model = self.full["model"]
        start, goal = diverse_route(model)
        fig3_block(self.report, model, self.sim, start, goal, readout="causal", truth=self.truth, grey=self.grey)
        if self.authors:
            from spikenav.paper.figures import farthest_pair

            s, t = farthest_pair(self.authors["model"].graph)
            fig3_block(self.report, self.authors["model"], self.a_src, s, t, readout="legacy")

    def fig4(self) -> None:
        fig4_block(self.report, self.results["learning"], self.sim)
        if self.authors:
            fig4_block(self.report, self.authors.get("learning"), self.a_src)

    def fig5(self) -> None:
        ad, model = self.full["adaptation"], self.full["model"]
        fig5_block(
            self.report,
            model.graph,
            model.costmap(STANDARD_LAYERS).values,
            [[tuple(c) for c in p] for p in ad["paths"]],
            [np.asarray(c["per_edge"]) for c in ad["changes"]],
            self.sim,
            obstacle=tuple(ad["obstacle"]),
            grey=self.grey,
            what=f"an obstacle placed at {tuple(ad['obstacle'])} on the learned route "
            f"{tuple(ad['start'])} -> {tuple(ad['goal'])}, driven and learned twice",
        )
        self.report.add_table(
            "Adaptation paths (simulation)",
            [
                {"updates": k, "path": " ".join(f"({r},{c})" for r, c in p), "avoids obstacle": av}
                for k, (p, av) in enumerate(zip(ad["paths"], ad["avoids_obstacle"]))
            ],
        )
        if self.authors and self.authors.get("adaptation"):
            aa = self.authors["adaptation"]
            am = self.authors["model"]
            fig5_block(
                self.report,
                am.graph,
                am.costmap(aa["layers"]).values,
                [[tuple(c) for c in n["path"]] for n in aa["networks"]],
                [np.asarray(c["delta"]) for c in aa["changes"]],
                self.a_src,
                labels=["chkpt.pkl (before)", "trial1.pkl (1 update)", "trial2.pkl (2 updates)"],
                what=f"route {tuple(aa['start'])} -> {tuple(aa['goal'])} on the three released networks",
            )

    def fig6(self) -> None:
        fig6_block(self.report, self.full["table2"], self.sim)
        if self.authors:
            fig6_block(
                self.report, self.authors["table2"], self.a_src, keep=("swp", "astar", "rrtstar", "naive", "dijkstra")
            )


_ABOUT = (
    "The robot learned per-edge cost layers (current, obstacle, slope, blocked) online with E-prop while the "
    "Spiking Wavefront Planner planned every trial. Each section below is one result of the paper, in the "
    "paper's order; within it, one block per source of numbers: a simulation (here: {sim}) or the authors' "
    "released robot data. The paper's published values appear only beside numbers on the same scale, i.e. "
    "computed from the authors' own map and logs, or from the Aldrich twin (the authors' waypoints and edges, "
    "the paper's settings and routes); a simulated world's own tables are rescaled over its own map and show "
    "no paper values."
)


def build_report(out: Path, results: dict, full: dict, extra: dict | None = None) -> Path:
    """Figures + HTML for one evaluated run; returns the HTML path.

    Parameters
    ----------
    out : report directory (``index.html`` is written there).
    results, full : from :func:`spikenav.paper.pipeline.evaluate_run` (``full["authors"]``:
        the authors' data reproduction, optional, with ``full["authors"]["source"]`` its label).
    extra : ``{section: [(source, result), ...]}``, optional
        More blocks per section from other sources, e.g. ``{"table1": [("simulation (twin)", rows)],
        "table2": [("simulation (twin)", rows)]}`` with rows as the simulation's (planner -> row), or
        a twin-vs-paper result (:func:`spikenav.report.twin.twin_extra`), drawn side by side.
    """
    from spikenav.viewer import write_page

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model, run = full["model"], Path(full["run"])
    authors = full.get("authors")
    sim = sim_source(results)
    report = Report(
        "spikenav: the paper's results, reproduced", settings=_settings(results, run, authors), figdir=out / "figures"
    )
    report.add_text(_ABOUT.format(sim=sim), heading="About this report")
    write_page(run, out / "view.html")
    report.add_raw(
        '<p class="note">To plan routes yourself on the learned map (and on the checkpoints of the run), '
        'open <a href="view.html">view.html</a>: click a start and a goal; the planner runs in the page.</p>'
    )
    sections = _Sections(
        report,
        results,
        full,
        sim,
        authors,
        authors_label(authors) if authors else "",
        load_truth(run),
        never_driven(model.layers),
    )
    for key, title in SECTIONS:
        report.add_section(title)
        getattr(sections, key)()
        for source, result in (extra or {}).get(key, ()):
            _extra_block(report, key, source, result)
    return report.write(out / "index.html")
