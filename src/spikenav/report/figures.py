"""Matplotlib (Agg) figures for the paper's results and the simulation experiments.

Every function takes plain arrays and a :class:`~spikenav.graph.WaypointGraph` (paths as
node ids or ``(row, col)`` cells), returns a :class:`matplotlib.figure.Figure` and never
shows it; :func:`save_png` / :func:`png_bytes` write or encode it (atomically, closing it).
Nodes are drawn at their GPS positions (x = longitude, y = latitude, aspect corrected for
latitude) when the graph is geodetic, else at local metres.

Functions
---------
plot_costmap          nodes coloured by mean incoming cost, optional coloured paths (Fig. 3)
plot_edge_changes     edges coloured by a signed per-edge change (Fig. 5, bottom)
plot_adaptation       paths after 0/1/2 updates + one edge-change panel per update (Fig. 5)
plot_learning_curve   MSE vs trial (Fig. 4)
plot_cost_vs_distance mean cost vs minimum path length with CI bands per planner (Fig. 6)
plot_learned_vs_true  two cost-map panels on one colour scale
animate_wave          GIF of the spike wave (first-spike times) and the read-out path
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..io.atomic import atomic_path, write_bytes_atomic  # noqa: E402

#: Default path colours (the paper's Fig. 3: current green, obstacle red, slope blue).
PATH_COLORS = {"current": "tab:green", "obstacle": "tab:red", "slope": "tab:blue"}
PLANNER_COLORS = {"swp": "tab:green", "astar": "tab:blue", "rrtstar": "tab:red", "naive": "tab:orange",
                  "dijkstra": "tab:purple", "astar_legacy": "tab:cyan", "dstar_lite": "tab:brown"}


# ---------------------------------------------------------------------- helpers
def node_positions(graph) -> tuple[np.ndarray, bool]:
    """(n, 2) plot coordinates and whether they are geodetic (lon, lat)."""
    if graph.latlon is not None:
        return np.column_stack([graph.latlon[:, 1], graph.latlon[:, 0]]), True
    return np.asarray(graph.xy, dtype=float), False


def _setup_axes(ax, graph, geo: bool) -> None:
    if geo:
        lat0 = float(np.mean(graph.latlon[:, 0])) if graph.n_nodes else 0.0
        ax.set_aspect(1.0 / max(np.cos(np.radians(lat0)), 1e-6))
        ax.set_xlabel("longitude (deg)")
        ax.set_ylabel("latitude (deg)")
        ax.ticklabel_format(useOffset=False, style="plain")
        ax.tick_params(labelsize=6)
        ax.locator_params(axis="x", nbins=4)
    else:
        ax.set_aspect("equal")
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")


def as_nodes(graph, path: Sequence) -> np.ndarray:
    """Node ids from a path given as node ids or (row, col) cells."""
    path = list(path)
    if path and isinstance(path[0], (tuple, list, np.ndarray)) and len(path[0]) == 2:
        return np.array([graph.node(tuple(int(v) for v in p)) for p in path], dtype=np.int64)
    return np.asarray(path, dtype=np.int64)


def mean_incoming(graph, values: np.ndarray) -> np.ndarray:
    """Per node, the mean of ``values`` over its incoming edges (NaN without any)."""
    values = np.asarray(values, dtype=float)
    tot = np.bincount(graph.indices, weights=values, minlength=graph.n_nodes)
    cnt = np.bincount(graph.indices, minlength=graph.n_nodes)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)


def _edge_segments(graph, pos):
    return np.stack([pos[graph.edge_src], pos[graph.indices]], axis=1)


def _draw_paths(ax, graph, pos, paths) -> None:
    for k, item in enumerate(paths or ()):
        if isinstance(item, Mapping):
            label, nodes, color = item.get("label"), item["path"], item.get("color")
        else:
            label, nodes, color = (list(item) + [None])[:3]
        nodes = as_nodes(graph, nodes)
        if len(nodes) == 0:
            continue
        lw = 2.5 + 1.5 * (len(paths) - 1 - k)  # overlapping paths stay visible: earlier ones are wider
        ax.plot(pos[nodes, 0], pos[nodes, 1], "-", color=color, lw=lw, alpha=0.85, label=label,
                solid_capstyle="round", zorder=3 + k)
        ax.plot(*pos[nodes[0]], "o", ms=8, mfc="white", mec="black", zorder=10)
        ax.plot(*pos[nodes[-1]], "*", ms=12, mfc="gold", mec="black", zorder=10)
    if paths and any((p.get("label") if isinstance(p, Mapping) else (list(p) + [None])[0]) for p in paths):
        ax.legend(loc="best", fontsize=7, framealpha=0.8)


def _costmap_axes(ax, graph, values, paths=None, title=None, cmap="viridis", vmin=None, vmax=None,
                  label="mean incoming cost"):
    pos, geo = node_positions(graph)
    seg = _edge_segments(graph, pos)
    ax.add_collection(LineCollection(seg, colors="0.85", linewidths=0.5, zorder=1))
    node_val = mean_incoming(graph, values)
    sc = ax.scatter(pos[:, 0], pos[:, 1], c=node_val, cmap=cmap, s=28, vmin=vmin, vmax=vmax, zorder=2,
                    edgecolors="0.3", linewidths=0.3)
    _draw_paths(ax, graph, pos, paths)
    _setup_axes(ax, graph, geo)
    ax.autoscale_view()
    if title:
        ax.set_title(title, fontsize=9)
    cb = ax.figure.colorbar(sc, ax=ax, shrink=0.8)
    cb.set_label(label, fontsize=8)
    return sc


# ---------------------------------------------------------------------- figures
def plot_costmap(graph, values: np.ndarray, paths: Sequence | None = None, title: str | None = None,
                 cmap: str = "viridis", label: str = "mean incoming cost") -> Figure:
    """Nodes at their positions coloured by the mean of ``values`` (per edge) over incoming edges.

    ``paths``: sequence of ``(label, path, color)`` or dicts ``{label, path, color}``; path =
    node ids or (row, col) cells. Start is a white circle, goal a gold star.
    """
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    _costmap_axes(ax, graph, values, paths, title, cmap, label=label)
    fig.tight_layout()
    return fig


def _edge_change_axes(ax, graph, delta, title=None, vmax=None):
    pos, geo = node_positions(graph)
    delta = np.asarray(delta, dtype=float)
    vmax = float(vmax if vmax is not None else max(np.abs(delta).max() if delta.size else 0.0, 1e-9))
    ax.scatter(pos[:, 0], pos[:, 1], s=6, c="0.6", zorder=1)
    nz = np.nonzero(delta)[0]
    order = nz[np.argsort(np.abs(delta[nz]))]
    seg = _edge_segments(graph, pos)[order]
    lc = LineCollection(seg, cmap="coolwarm", linewidths=2.0, zorder=2)
    lc.set_array(delta[order])
    lc.set_clim(-vmax, vmax)
    ax.add_collection(lc)
    _setup_axes(ax, graph, geo)
    ax.autoscale_view()
    if title:
        ax.set_title(title, fontsize=9)
    cb = ax.figure.colorbar(lc, ax=ax, shrink=0.8)
    cb.set_label("change of combined cost", fontsize=8)
    return lc


def plot_edge_changes(graph, delta: np.ndarray, title: str | None = None) -> Figure:
    """Edges coloured by a signed per-edge change (unchanged edges are not drawn)."""
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    _edge_change_axes(ax, graph, delta, title)
    fig.tight_layout()
    return fig


def plot_adaptation(graph, values: np.ndarray, paths: Sequence[Sequence], deltas: Sequence[np.ndarray],
                    labels: Sequence[str] | None = None, obstacle: tuple[int, int] | None = None,
                    colors: Sequence[str] = ("tab:red", "tab:blue", "tab:green", "tab:purple")) -> Figure:
    """Fig. 5: planned paths after 0, 1, 2 ... updates over the first cost map (top), and
    one panel per update with the per-edge change of the combined map (bottom)."""
    n_d = max(len(deltas), 1)
    fig = plt.figure(figsize=(4.2 * n_d, 9.0))
    gs = fig.add_gridspec(2, n_d, height_ratios=[1.2, 1.0])
    ax = fig.add_subplot(gs[0, :])
    labels = list(labels or [f"after {k} update{'s' if k != 1 else ''}" for k in range(len(paths))])
    items = [(labels[k], p, colors[k % len(colors)]) for k, p in enumerate(paths)]
    _costmap_axes(ax, graph, values, items, "planned paths")
    if obstacle is not None:
        pos, _ = node_positions(graph)
        ax.plot(*pos[graph.node(obstacle)], "*", ms=18, mfc="yellow", mec="black", zorder=12)
    vmax = max([float(np.abs(d).max()) for d in deltas if np.size(d)] + [1e-9])
    for k, d in enumerate(deltas):
        _edge_change_axes(fig.add_subplot(gs[1, k]), graph, d, f"change after update {k + 1}", vmax=vmax)
    fig.tight_layout()
    return fig


def plot_learning_curve(trials: Sequence[float], mse: Sequence[float], title: str = "learning curve") -> Figure:
    """MSE of each trial's map against the final map (Fig. 4)."""
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    ax.plot(np.asarray(trials), np.asarray(mse), "-o", ms=3, color="tab:blue")
    ax.set_xlabel("trial")
    ax.set_ylabel("MSE vs final delays")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_cost_vs_distance(curves: Mapping[str, Mapping[str, Sequence[float]]], title: str = "cost vs distance",
                          xlabel: str = "minimum path length (m)", ylabel: str = "mean normalized cost",
                          labels: Mapping[str, str] | None = None) -> Figure:
    """Fig. 6: ``curves[planner] = {"x", "mean", "lo", "hi"}`` (lo/hi optional: a CI band)."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for k, (name, c) in enumerate(curves.items()):
        x, mean = np.asarray(c["x"], float), np.asarray(c["mean"], float)
        color = PLANNER_COLORS.get(name, f"C{k}")
        ax.plot(x, mean, "-", color=color, label=(labels or {}).get(name, name))
        if c.get("lo") is not None and c.get("hi") is not None:
            ax.fill_between(x, np.asarray(c["lo"], float), np.asarray(c["hi"], float), color=color, alpha=0.2, lw=0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_learned_vs_true(graph, learned: np.ndarray, true: np.ndarray, titles: Sequence[str] = ("learned", "true"),
                         paths: Sequence | None = None) -> Figure:
    """Two cost-map panels (per-edge values) on one colour scale."""
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.8))
    a, b = mean_incoming(graph, learned), mean_incoming(graph, true)
    both = np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)]])
    vmin, vmax = (float(both.min()), float(both.max())) if both.size else (None, None)
    for ax, v, t in zip(axes, (learned, true), titles):
        _costmap_axes(ax, graph, v, paths, t, vmin=vmin, vmax=vmax)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------- output
def png_bytes(fig: Figure, dpi: int = 110, close: bool = True) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    if close:
        plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write the figure as PNG atomically (and close it); returns the path."""
    path = Path(path)
    write_bytes_atomic(path, png_bytes(fig, dpi))
    return path


def animate_wave(graph, first_spike_times: np.ndarray, path: Sequence | None, out_gif: str | Path,
                 max_frames: int = 40, fps: int = 8, dpi: int = 60) -> Path:
    """GIF of the spike wave: nodes light up at their first-spike time (-1 = never); the
    read-out ``path`` is drawn in the last frame. At most ``max_frames`` frames (time is
    subsampled), small size. Written atomically; returns ``out_gif``."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    out_gif = Path(out_gif)
    t = np.asarray(first_spike_times, dtype=np.int64)
    fired = t >= 0
    t_end = int(t[fired].max()) if fired.any() else 0
    n_frames = int(max(2, min(max_frames, t_end + 2)))
    times = np.unique(np.linspace(0, t_end, n_frames - 1).round().astype(int)).tolist()
    times.append(t_end)  # the last frame repeats the final time and shows the path
    pos, geo = node_positions(graph)
    fig, ax = plt.subplots(figsize=(4.0, 3.6))
    ax.add_collection(LineCollection(_edge_segments(graph, pos), colors="0.9", linewidths=0.4, zorder=1))
    sc = ax.scatter(pos[:, 0], pos[:, 1], s=14, c=np.zeros(graph.n_nodes), cmap="plasma", vmin=0,
                    vmax=max(t_end, 1), zorder=2)
    (line,) = ax.plot([], [], "-", color="tab:green", lw=2.5, zorder=3)
    title = ax.set_title("", fontsize=8)
    _setup_axes(ax, graph, geo)
    ax.autoscale_view()
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel("")
    ax.set_ylabel("")
    nodes = as_nodes(graph, path) if path is not None else np.zeros(0, np.int64)
    grey = np.array([0.85, 0.85, 0.85, 1.0])
    cmap = plt.get_cmap("plasma")

    def frame(k):
        now = times[k]
        on = fired & (t <= now)
        colors = np.tile(grey, (graph.n_nodes, 1))
        colors[on] = cmap(t[on] / max(t_end, 1))
        sc.set_facecolors(colors)
        if k == len(times) - 1 and len(nodes):
            line.set_data(pos[nodes, 0], pos[nodes, 1])
        title.set_text(f"spike wave, t = {now}")
        return sc, line, title

    anim = FuncAnimation(fig, frame, frames=len(times), blit=False)
    try:
        with atomic_path(out_gif, suffix=".gif") as tmp:  # the writer picks its format by suffix
            anim.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
    finally:
        plt.close(fig)
    return out_gif
