"""Figures of one spike wave: nodes coloured by first-spike time, and the wave as a GIF."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from spikenav._util.atomic import atomic_path
from spikenav.report.figstyle import STYLE  # noqa: F401  (the backend and type sizes are set on import)
from spikenav.report.mapplot import GREY, as_nodes, draw_map, positions


def wave_colors(first_spike_times: np.ndarray, cmap: str = "plasma") -> tuple[np.ndarray, int]:
    """(n, 4) RGBA of each node at its first-spike time (grey: never fired) and the last time."""
    t = np.asarray(first_spike_times, dtype=np.int64)
    fired = t >= 0
    t_end = int(t[fired].max()) if fired.any() else 0
    colors = np.tile(matplotlib.colors.to_rgba(GREY), (len(t), 1))
    colors[fired] = plt.get_cmap(cmap)(t[fired] / max(t_end, 1))
    return colors, t_end


def plot_wave(
    graph,
    first_spike_times: np.ndarray,
    path: Sequence | None = None,
    title: str | None = None,
    node_gid: str | None = None,
    path_gid: str | None = None,
    figsize=(7.0, 6.0),
) -> Figure:
    """Nodes coloured by first-spike time (colour bar in steps), start and goal marked, the path drawn.

    ``node_gid`` / ``path_gid`` name the SVG groups of the nodes and the path (the report's wave
    widget recolours the nodes frame by frame).
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    pos = positions(graph)
    colors, t_end = wave_colors(first_spike_times)
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    draw_map(ax, graph, None, bar=True)
    size = 60 if graph.n_nodes < 600 else (14 if graph.n_nodes < 5000 else 3)
    sc = ax.scatter(pos[:, 0], pos[:, 1], s=size, facecolors=colors, edgecolors="0.35", linewidths=0.4, zorder=4)
    if node_gid:
        sc.set_gid(node_gid)
    nodes = as_nodes(graph, path) if path is not None else np.zeros(0, np.int64)
    if len(nodes):
        (ln,) = ax.plot(pos[nodes, 0], pos[nodes, 1], "-", color="#00a651", lw=3, zorder=5, label="read-out path")
        if path_gid:
            ln.set_gid(path_gid)
        ax.plot(*pos[nodes[0]], "o", ms=12, mfc="white", mec="black", mew=1.8, zorder=20)
        ax.plot(*pos[nodes[-1]], "*", ms=18, mfc="gold", mec="black", zorder=20)
        ax.legend(
            handles=[
                Line2D([], [], ls="none", marker="o", ms=9, mfc="white", mec="black", label="start"),
                Line2D([], [], ls="none", marker="*", ms=13, mfc="gold", mec="black", label="goal"),
                Line2D([], [], color="#00a651", lw=3, label="read-out path"),
                Line2D([], [], ls="none", marker="o", ms=8, mfc=GREY, mec="0.35", label="not fired yet"),
            ],
            loc="best",
            fontsize=8,
            framealpha=0.85,
        )
    cb = fig.colorbar(ScalarMappable(Normalize(0, max(t_end, 1)), cmap="plasma"), ax=ax, shrink=0.85, pad=0.02)
    cb.set_label("first-spike time (steps)")
    ax.set_title(title or "spike wave")
    return fig


def animate_wave(
    graph,
    first_spike_times: np.ndarray,
    path: Sequence | None,
    out_gif: str | Path,
    max_frames: int = 40,
    fps: int = 8,
    dpi: int = 90,
) -> Path:
    """GIF of the spike wave: nodes light up (coloured by first-spike time) as the wave reaches
    them (-1 = never); the read-out ``path`` appears in the last frame. At most ``max_frames``
    frames (time is subsampled). Written atomically; returns ``out_gif``.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    out_gif = Path(out_gif)
    t = np.asarray(first_spike_times, dtype=np.int64)
    colors, t_end = wave_colors(t)
    n_frames = int(max(2, min(max_frames, t_end + 2)))
    times = np.unique(np.linspace(0, t_end, n_frames - 1).round().astype(int)).tolist()
    times.append(t_end)  # the last frame repeats the final time and shows the path
    fig = plot_wave(graph, t, path, node_gid="nodes", path_gid="path", figsize=(6.4, 5.6))
    ax = fig.axes[0]
    sc = next(c for c in ax.collections if c.get_gid() == "nodes")
    line = next((ln for ln in ax.lines if ln.get_gid() == "path"), None)
    title = ax.title
    grey = np.array(matplotlib.colors.to_rgba(GREY))

    def frame(k):
        now = times[k]
        c = colors.copy()
        c[(t < 0) | (t > now)] = grey
        sc.set_facecolor(c)  # type: ignore[arg-type]  # (n, 4) RGBA array: documented, not in the stubs; no colour array on the scatter: nothing resets these at draw time
        if line is not None:
            line.set_visible(k == len(times) - 1)
        title.set_text(f"spike wave, t = {now} of {t_end} steps")
        return (sc,)

    anim = FuncAnimation(fig, frame, frames=len(times), blit=False)
    try:
        with atomic_path(out_gif, suffix=".gif") as tmp:  # the writer picks its format by suffix
            anim.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
    finally:
        plt.close(fig)
    return out_gif
