"""Matplotlib (Agg) figures for the paper's results and the simulation experiments.

Every function takes plain arrays and a :class:`~spikenav.core.graph.WaypointGraph` (paths as
node ids or ``(row, col)`` cells), returns a :class:`matplotlib.figure.Figure` and never
shows it. :func:`svg_text` gives the vector SVG the report inlines (text kept as text);
:func:`save_figure` writes SVG or PNG by suffix, :func:`save_png` / :func:`png_bytes` PNG
(atomically, closing the figure). Maps are drawn by :mod:`.mapplot`: waypoints at their
positions in metres, edges coloured by their cost, never-driven edges grey, a scale bar.

Functions
---------
plot_costmap          edges coloured by cost, optional coloured paths (Fig. 3)
plot_edge_changes     edges coloured by a signed per-edge change (Fig. 5, bottom)
plot_adaptation       paths after 0/1/2 updates with the obstacle + one edge-change panel per update (Fig. 5)
plot_learning_curve   an error against trial (Fig. 4)
plot_cost_vs_distance mean cost vs minimum path length with CI bands per planner (Fig. 6)
plot_learned_vs_true  two cost maps on one colour scale
plot_wave             first-spike times of one wave with the path (the wave widget's picture) (in :mod:`.wavefig`)
animate_wave          GIF of the spike wave spreading, then the read-out path
"""

from __future__ import annotations

import io
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from spikenav._util.atomic import write_bytes_atomic, write_text_atomic
from spikenav.report.figstyle import STYLE  # noqa: F401  (importable from here as before)
from spikenav.report.mapplot import GREY, as_nodes, draw_map, draw_paths, half_segments, positions, scale_bar
from spikenav.report.wavefig import animate_wave, plot_wave, wave_colors  # noqa: F401  (part of this module's API)

#: Default path colours (the paper's Fig. 3: current green, obstacle red, slope blue).
PATH_COLORS = {"current": "tab:green", "obstacle": "tab:red", "slope": "tab:blue"}
PLANNER_COLORS = {
    "swp": "tab:green",
    "astar": "tab:blue",
    "rrtstar": "tab:red",
    "naive": "tab:orange",
    "dijkstra": "tab:purple",
    "astar_legacy": "tab:cyan",
    "dstar_lite": "tab:brown",
}
__all__ = [
    "PATH_COLORS",
    "PLANNER_COLORS",
    "as_nodes",
    "plot_costmap",
    "plot_edge_changes",
    "plot_adaptation",
    "plot_learning_curve",
    "plot_cost_vs_distance",
    "plot_learned_vs_true",
    "plot_wave",
    "animate_wave",
    "svg_text",
    "save_figure",
    "save_png",
    "png_bytes",
]


# ---------------------------------------------------------------------- maps
def plot_costmap(
    graph,
    values: np.ndarray,
    paths: Sequence | None = None,
    title: str | None = None,
    cmap: str = "viridis",
    label: str = "edge cost (combined, rescaled to 1-10)",
    grey: np.ndarray | None = None,
) -> Figure:
    """Edges coloured by ``values`` (per edge); ``grey`` marks edges never driven.

    ``paths``: sequence of ``(label, path, color)`` or dicts ``{label, path, color}``; path =
    node ids or (row, col) cells. Start is a white circle, goal a gold star.
    """
    fig, ax = plt.subplots(figsize=(7.0, 6.0), constrained_layout=True)
    draw_map(ax, graph, values, cmap=cmap, label=label, grey=grey)
    draw_paths(ax, graph, paths)
    _grey_note(ax, grey)
    if title:
        ax.set_title(title)
    return fig


def _grey_note(ax, grey) -> None:
    if grey is not None and np.any(grey):
        handles = list(ax.get_legend().legend_handles) if ax.get_legend() else []
        handles.append(Line2D([], [], color=GREY, lw=2, label="never driven (initial cost)"))
        ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)


def _edge_change_axes(ax, graph, delta, title=None, vmax=None, colorbar=True):
    delta = np.asarray(delta, dtype=float)
    vmax = float(vmax if vmax is not None else max(np.abs(delta).max() if delta.size else 0.0, 1e-9))
    pos = positions(graph)
    seg = half_segments(graph, pos)
    unchanged = delta == 0
    ax.add_collection(LineCollection(seg[unchanged], colors="0.88", linewidths=0.8, zorder=1))
    nz = np.flatnonzero(~unchanged)
    order = nz[np.argsort(np.abs(delta[nz]))]
    lc = LineCollection(seg[order], cmap="coolwarm", linewidths=2.4, zorder=2)  # type: ignore[arg-type]  # (m, 2, 2) array: documented, not in the stubs
    lc.set_array(delta[order])
    lc.set_clim(-vmax, vmax)
    ax.add_collection(lc)
    ax.scatter(pos[:, 0], pos[:, 1], s=4, c="0.4", zorder=1.5, linewidths=0)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.autoscale_view()
    scale_bar(ax)
    if title:
        ax.set_title(title)
    if colorbar:
        cb = ax.figure.colorbar(lc, ax=ax, shrink=0.85, pad=0.02)
        cb.set_label("change of edge cost (red: up, blue: down)")
    return lc


def plot_edge_changes(graph, delta: np.ndarray, title: str | None = None) -> Figure:
    """Edges coloured by a signed per-edge change (unchanged edges light grey)."""
    fig, ax = plt.subplots(figsize=(7.0, 6.0), constrained_layout=True)
    _edge_change_axes(ax, graph, delta, title)
    return fig


def same_paths_note(paths: Sequence[Sequence], labels: Sequence[str]) -> dict[int, str]:
    """For each path equal to a later one, ``index -> "same as <later label>"`` (it is drawn under it)."""
    out = {}
    norm = [
        [tuple(int(v) for v in c) if isinstance(c, (list, tuple, np.ndarray)) else int(c) for c in p] for p in paths
    ]
    for k in range(len(norm)):
        for j in range(len(norm) - 1, k, -1):
            if norm[j] == norm[k]:
                out[k] = f"same as {labels[j]}"
                break
    return out


def plot_adaptation(
    graph,
    values: np.ndarray,
    paths: Sequence[Sequence],
    deltas: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    obstacle: tuple[int, int] | None = None,
    colors: Sequence[str] = ("tab:red", "tab:blue", "tab:green", "tab:purple"),
    grey: np.ndarray | None = None,
) -> Figure:
    """Fig. 5: planned paths after 0, 1, 2 ... updates over the first cost map with the obstacle
    marked (top), and one panel per update with the per-edge change of the combined map (bottom).
    A path identical to a later one says so in the legend (it is drawn wider, under it).
    """
    n_d = max(len(deltas), 1)
    fig = plt.figure(figsize=(max(5.2 * n_d, 7.5), 11.0), constrained_layout=True)
    gs = fig.add_gridspec(2, n_d, height_ratios=[1.25, 1.0])
    ax = fig.add_subplot(gs[0, :])
    labels = list(labels or [f"after {k} update{'s' if k != 1 else ''}" for k in range(len(paths))])
    notes = same_paths_note(paths, labels)
    items = [
        (labels[k] + (f" ({notes[k]})" if k in notes else ""), p, colors[k % len(colors)]) for k, p in enumerate(paths)
    ]
    draw_map(ax, graph, values, grey=grey, label="edge cost before the updates")
    handles = draw_paths(ax, graph, items, legend=False)
    if obstacle is not None:
        pos = positions(graph)
        ax.plot(*pos[graph.node(obstacle)], "X", ms=15, mfc="black", mec="white", mew=1.5, zorder=25)
        handles.append(Line2D([], [], ls="none", marker="X", ms=11, mfc="black", mec="white", label="obstacle"))
    if grey is not None and np.any(grey):
        handles.append(Line2D([], [], color=GREY, lw=2, label="never driven (initial cost)"))
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)
    ax.set_title("planned paths")
    vmax = max([float(np.abs(d).max()) for d in deltas if np.size(d)] + [1e-9])
    for k, d in enumerate(deltas):
        _edge_change_axes(fig.add_subplot(gs[1, k]), graph, d, f"change after update {k + 1}", vmax=vmax)
    return fig


def plot_learned_vs_true(
    graph,
    learned: np.ndarray,
    true: np.ndarray,
    titles: Sequence[str] = ("learned", "true"),
    paths: Sequence | None = None,
    grey: np.ndarray | None = None,
    label: str = "mean of the layers per edge",
) -> Figure:
    """Two maps of per-edge values on one colour scale (``grey``: never-driven edges, left only)."""
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.4), constrained_layout=True)
    both = np.concatenate([np.asarray(learned, float), np.asarray(true, float)])
    vmin, vmax = float(np.nanmin(both)), float(np.nanmax(both))
    for k, (ax, v, t) in enumerate(zip(axes, (learned, true), titles)):
        draw_map(ax, graph, v, vmin=vmin, vmax=vmax, grey=grey if k == 0 else None, colorbar=(k == 1), label=label)
        draw_paths(ax, graph, paths)
        if k == 0:
            _grey_note(ax, grey)
        ax.set_title(t)
    return fig


# ---------------------------------------------------------------------- curves
def plot_learning_curve(
    trials: Sequence[float], mse: Sequence[float], title: str = "learning curve", ylabel: str = "mean squared error"
) -> Figure:
    """An error after each trial (Fig. 4)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8), constrained_layout=True)
    ax.plot(np.asarray(trials), np.asarray(mse), "-o", ms=2.5, color="tab:blue")
    ax.set_xlabel("trial")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return fig


def plot_cost_vs_distance(
    curves: Mapping[str, Mapping[str, Sequence[float]]],
    title: str = "cost vs distance",
    xlabel: str = "minimum path length (m)",
    ylabel: str = "mean normalized cost",
    labels: Mapping[str, str] | None = None,
) -> Figure:
    """Fig. 6: ``curves[planner] = {"x", "mean", "lo", "hi"}`` (lo/hi optional: a CI band)."""
    fig, ax = plt.subplots(figsize=(6.8, 4.4), constrained_layout=True)
    for k, (name, c) in enumerate(curves.items()):
        x, mean = np.asarray(c["x"], float), np.asarray(c["mean"], float)
        color = PLANNER_COLORS.get(name, f"C{k}")
        ax.plot(x, mean, "-", color=color, label=(labels or {}).get(name, name))
        if c.get("lo") is not None and c.get("hi") is not None:
            ax.fill_between(x, np.asarray(c["lo"], float), np.asarray(c["hi"], float), color=color, alpha=0.2, lw=0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


# ---------------------------------------------------------------------- the wave
# ---------------------------------------------------------------------- output
def svg_text(fig: Figure, close: bool = True, inline: bool = True) -> str:
    """The figure as SVG text (vector; text as text), without the XML prolog.

    ``inline``: for an HTML page (no RDF metadata, no namespace declarations, implied there);
    else a standalone SVG document's root element.
    """
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    if close:
        plt.close(fig)
    text = buf.getvalue()
    text = text[text.index("<svg") :]
    if not inline:
        return text
    text = re.sub(r"<metadata>.*?</metadata>\s*", "", text, count=1, flags=re.S)  # RDF boilerplate
    return re.sub(r'\s+xmlns(:xlink)?="[^"]*"', "", text, count=2)  # implied inside HTML


def png_bytes(fig: Figure, dpi: int = 150, close: bool = True) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    if close:
        plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Write the figure as PNG atomically (and close it); returns the path."""
    path = Path(path)
    write_bytes_atomic(path, png_bytes(fig, dpi))
    return path


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write SVG or PNG by the suffix of ``path`` (atomically, closing the figure)."""
    path = Path(path)
    if path.suffix.lower() == ".svg":
        write_text_atomic(
            path, '<?xml version="1.0" encoding="utf-8" standalone="no"?>\n' + svg_text(fig, inline=False)
        )
        return path
    return save_png(fig, path)
