"""Building the Aldrich Park twin: fitting a :class:`~spikenav.worlds.aldrich.twin.TwinSpec` to the
authors' network by simulating it, and the twin world made from it.

The spec (:mod:`spikenav.worlds.aldrich.twin`) is plain data; the world
(:mod:`spikenav.worlds.aldrich.world`) drives on a spec; this module sits above both, because
the fit runs the world on trial specs (the simulator corrects the analytic terrain and
resistance models).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from spikenav.core.graph import WaypointGraph
from spikenav.worlds.aldrich import fit as twin_fit
from spikenav.worlds.aldrich import grade as twin_grade
from spikenav.worlds.aldrich import resistance as twin_resistance
from spikenav.worlds.aldrich import terrain_fit
from spikenav.worlds.aldrich.twin import (
    BENCH_BLOCKED,
    BENCH_RADIUS_M,
    CELL_ROUGH,
    CURRENT_BAND,
    MAX_TREES,
    N_PEDESTRIANS,
    RESISTANCE_ROUNDS,
    RESISTANCE_SMOOTH,
    ROOTS,
    SLOPE_BAND,
    TERRAIN_NODE_MEANS,
    TERRAIN_ROUNDS,
    TERRAIN_SMOOTH,
    TREE_RADIUS_M,
    TREE_RING_M,
    TREES_PER_COST,
    TWIN_LAYERS,
    TwinDataError,
    TwinSpec,
    band_reading,
    network_path,
)
from spikenav.worlds.aldrich.world import AldrichWorld, twin_config
from spikenav.worlds.park.config import WorldConfig
from spikenav.worlds.park.faults import SensorFaults

_CACHE: dict = {}


def load_twin(
    path: str | Path | None = None, holdout=(), targets: dict | None = None, per_edge: bool = False
) -> TwinSpec:
    """The twin of the network at ``path`` (default: the authors' data), built once per process
    (per ``holdout``, the waypoints the fit must not see, ``targets`` and ``per_edge``; see :func:`build_twin`).

    Raises
    ------
    TwinDataError
        Missing data; :class:`~spikenav.core.errors.LegacyFormatError` for a malformed file.

    Examples
    --------
    Skipped here: the fit needs the authors' ``fixed_wgts.pkl`` (``spikenav data fetch``) and takes seconds.

    >>> from spikenav.worlds.aldrich import load_twin
    >>> spec = load_twin()  # doctest: +SKIP
    >>> spec.graph.n_nodes, len(spec.removed_cells)  # doctest: +SKIP
    (243, 46)
    """
    p = network_path(path)
    data = p.read_bytes()
    key = hashlib.sha256(data).hexdigest()
    held = tuple(sorted(int(v) for v in holdout))
    if targets is not None:
        key += (
            ":"
            + hashlib.sha256(
                b"".join(np.ascontiguousarray(targets[k], float).tobytes() for k in sorted(targets))
            ).hexdigest()
        )
    if (key, held, per_edge) not in _CACHE:
        _CACHE.clear()
        _CACHE[(key, held, per_edge)] = build_twin(p, key, held, targets, per_edge)
    return _CACHE[(key, held, per_edge)]


def build_twin(
    path: Path, sha256: str = "", holdout=(), targets: dict | None = None, per_edge: bool = False
) -> TwinSpec:
    """Fit the twin to the network at ``path`` (a few seconds; use :func:`load_twin`).

    ``holdout``: waypoints (node ids) whose incoming delays the fit must not see: their edges
    count as not driven, so their targets are the fill of the other waypoints' (a twin scored
    on them was not fitted to them; :mod:`spikenav.paper.training_replay`). Their obstacle
    target is the harmonic fill of the others' (held back is unknown, not empty); a waypoint
    never driven has none.

    ``per_edge``: fit each driven edge's costs, not the means into each waypoint: the terrain
    also carries the grade the current's asymmetry implies (:mod:`spikenav.worlds.aldrich.grade`),
    the current band is derived from it, and the rolling resistance is fitted leg by leg. For
    ``targets`` that are measured leg costs (the replay's, learned by the driven-edge rule); a
    filled-in network's current holds node means where it was not learned, which carry no grade.

    The steps, in order: the terrain toward the slope targets (corrected with the simulator),
    the trees, benches and walkway from the obstacle and blocked layers, the rolling resistance
    per cell toward the current targets, and the obstacle band.
    """
    g, real = _read_network(path, targets)
    rows, cols, node_at, removed = _grid_cells(g)
    frame = twin_fit.AffineFrame.fit(g.rowcol, g.xy)
    driven = twin_fit.driven_edges(real) if targets is None else np.asarray(targets["driven"], bool).copy()
    if len(holdout):
        driven &= ~np.isin(g.edge_dst, np.asarray(sorted(holdout), dtype=np.int64))
    target, node_target = _targets(g, real, driven, holdout)
    slope_t = band_reading(target["slope"], SLOPE_BAND)
    grade = None
    if per_edge:
        _, potential = twin_grade.grade_potential(g.edge_src, g.edge_dst, target["current"], driven, g.n_nodes)
        grade = twin_grade.edge_grades(potential, g.edge_src, g.edge_dst)
    heights, info = _fit_terrain(g, frame, (rows, cols), slope_t, driven, grade=grade)
    n = g.n_nodes
    crr = np.full(n + 1, 0.1)
    crr[n] = ROOTS[0]
    spec = TwinSpec(
        network=Path(path).name,
        sha256=sha256,
        graph=g,
        removed_cells=removed,
        frame=frame,
        real=real,
        driven=driven,
        target=target,
        height=twin_fit.Heightfield(frame, heights),
        cell_crr=crr,
        node_at=node_at,
        trees=np.zeros((0, 3)),
        benches=np.zeros((0, 3)),
        walkway=g.xy[[0, 1]].copy(),
        n_pedestrians=0,
        bands={"current": CURRENT_BAND, "slope": SLOPE_BAND, "obstacle": (0.0, 0.5)},
    )
    fit = {"terrain_model_r": info["r"]}
    info = _correct_terrain(spec, slope_t, grade, info.get("grade_scale")) or info
    if grade is not None:
        # The band from the final terrain's scale: one cost unit of grade is gain * scale amperes.
        cfg = WorldConfig()
        gain = cfg.mass_kg * 9.81 / 2 / cfg.force_per_A_N
        spec.bands["current"] = twin_grade.current_band(CURRENT_BAND[0], info["grade_scale"], gain)
        fit.update(grade_scale_rad=info["grade_scale"], grade_r=info["grade_r"])
    current_t = band_reading(target["current"], spec.bands["current"])
    # Obstacles: trees where the obstacle layer is high, benches where the blocked layer is.
    spec.trees = _place_trees(spec, node_target["obstacle"])
    spec.benches = np.array(
        [(g.xy[i, 0], g.xy[i, 1], BENCH_RADIUS_M) for i in range(n) if node_target["blocked"][i] >= BENCH_BLOCKED]
    ).reshape(-1, 3)
    spec.walkway = _walkway(g, node_target["obstacle"])
    spec.n_pedestrians = N_PEDESTRIANS
    _fit_resistance(spec, current_t, per_edge)
    sim = _simulate(spec, bare=False)
    fit.update(_fit_figures(sim, slope_t, current_t, driven))
    fit["obstacle_node_r"] = _fit_obstacle_band(spec, sim["obstacle"], target["obstacle"])
    spec.fit = fit
    return spec


def _read_network(path: Path, targets: dict | None) -> tuple[WaypointGraph, dict[str, np.ndarray]]:
    """The network's waypoint graph and the layers the twin reproduces (``targets`` replacing them)."""
    from spikenav.formats.authors.legacy import legacy_parts

    model = legacy_parts(path)  # the graph and layers (the Model is built a layer up)
    g = model.graph
    missing = [name for name in TWIN_LAYERS if name not in model.layers]
    if missing:
        raise TwinDataError(f"{Path(path).name} has no {missing[0]!r} layer; the twin needs {', '.join(TWIN_LAYERS)}")
    if g.n_nodes > 254:  # one surface id per waypoint cell plus the roots, in the simulator's uint8 map
        raise TwinDataError(f"{Path(path).name} has {g.n_nodes} waypoints; the twin supports at most 254")
    real = {name: np.asarray((targets or {}).get(name, model.layers[name]), float).copy() for name in TWIN_LAYERS}
    return g, real


def _grid_cells(g: WaypointGraph) -> tuple[int, int, np.ndarray, tuple[tuple[int, int], ...]]:
    """Rows, columns, the node id per grid cell (-1: none) and the removed cells."""
    rows, cols = g.shape if g.shape is not None else (int(g.rowcol[:, 0].max()) + 1, int(g.rowcol[:, 1].max()) + 1)
    node_at = np.full((rows, cols), -1, np.int64)
    node_at[g.rowcol[:, 0], g.rowcol[:, 1]] = np.arange(g.n_nodes)
    removed = tuple((int(r), int(c)) for r, c in zip(*np.nonzero(node_at < 0)))
    return rows, cols, node_at, removed


def _targets(
    g: WaypointGraph, real: dict[str, np.ndarray], driven: np.ndarray, holdout=()
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per-edge and per-node targets: the real value where the robot drove, the harmonic fill of node means elsewhere."""
    src, dst = g.edge_src, g.edge_dst
    held = np.asarray(sorted(holdout), dtype=np.int64)
    target, node_target = {}, {}
    for name in TWIN_LAYERS:
        nm = twin_fit.node_means(dst, real[name], driven, g.n_nodes)
        # Silent data: current and slope vary smoothly (harmonic fill); no evidence of an
        # obstacle or a blockage means none (the minimum cost 1), but a held-back waypoint's
        # obstacles are unknown, not absent: the fill of its neighbours' (trees stand in groves).
        if name in ("current", "slope"):
            nm = twin_fit.harmonic_fill(src, dst, nm)
        else:
            filled = np.where(np.isfinite(nm), nm, 1.0)
            if name == "obstacle" and len(held):
                filled[held] = twin_fit.harmonic_fill(src, dst, nm)[held]
            nm = filled
        node_target[name] = nm
        target[name] = np.where(driven, real[name], nm[dst])
    return target, node_target


def _fit_terrain(
    g: WaypointGraph,
    frame: twin_fit.AffineFrame,
    shape: tuple[int, int],
    goal: np.ndarray,
    driven: np.ndarray,
    init: np.ndarray | None = None,
    grade: np.ndarray | None = None,
    grade_scale: float | None = None,
) -> tuple[np.ndarray, dict]:
    """Grid heights whose legs read the slope readings ``goal`` (the analytic slope model)."""
    cfg = WorldConfig()
    noise = math.hypot(CELL_ROUGH, cfg.imu_tilt_sd_rad)
    return terrain_fit.fit_terrain(
        frame,
        shape,
        g.xy[g.edge_src],
        g.xy[g.edge_dst],
        goal,
        driven,
        noise,
        cfg.reach_m,
        smooth=TERRAIN_SMOOTH,
        init=init,
        dst=g.edge_dst if TERRAIN_NODE_MEANS else None,
        grade=grade,
        grade_scale=grade_scale,
    )


def _correct_terrain(
    spec: TwinSpec, slope_t: np.ndarray, grade: np.ndarray | None = None, grade_scale: float | None = None
) -> dict | None:
    """Correct the analytic slope model with the simulator: refit toward target + (target - simulated).

    Returns the last refit's figures (None without a round).
    """
    goal = slope_t.copy()
    info = None
    for _ in range(TERRAIN_ROUNDS):
        sim = _simulate(spec)["slope"]
        goal = goal + (slope_t - sim) * spec.driven
        heights, info = _fit_terrain(
            spec.graph,
            spec.frame,
            spec.node_at.shape,
            np.maximum(goal, 1e-3),
            spec.driven,
            init=spec.height.heights,
            grade=grade,
            grade_scale=grade_scale,
        )
        spec.height = twin_fit.Heightfield(spec.frame, heights)
        grade_scale = info.get("grade_scale", grade_scale)
    return info


def _fit_resistance(spec: TwinSpec, current_t: np.ndarray, per_edge: bool = False) -> None:
    """Rolling resistance per cell, toward the current target, with the terrain final and the
    trees and benches in place (avoiding a tree turns the robot; a bench stalls it).
    """
    g, cfg = spec.graph, WorldConfig()
    W = twin_resistance.leg_cell_fractions(
        spec.frame, spec.node_at, g.xy[g.edge_src], g.xy[g.edge_dst], g.n_nodes, cfg.reach_m
    )
    gain = cfg.mass_kg * 9.81 / 2 / cfg.force_per_A_N
    for _ in range(RESISTANCE_ROUNDS):
        sim = _simulate(spec, bare=False)
        use = spec.driven & (sim["timeout"] < 0.5)  # a leg that times out teaches nothing but "blocked"
        spec.cell_crr = twin_resistance.fit_resistance_step(
            W,
            sim["current"],
            current_t,
            use,
            spec.cell_crr,
            gain,
            g.edge_src,
            g.edge_dst,
            smooth=RESISTANCE_SMOOTH,
            per_edge=per_edge,
        )


def _fit_obstacle_band(spec: TwinSpec, simulated: np.ndarray, target: np.ndarray) -> float:
    """Set the obstacle band and return how well it fits (Pearson r over the node means).

    The band is the fraction of ticks with an obstacle in view that reads cost 10, fitted (least
    squares through cost 1 at no obstacle) to the node means of the layer.
    """
    dst, driven, n = spec.graph.edge_dst, spec.driven, spec.graph.n_nodes
    f = twin_fit.node_means(dst, simulated, driven, n)
    c = twin_fit.node_means(dst, target, driven, n) - 1.0
    ok = np.isfinite(f) & np.isfinite(c)
    scale = float(np.dot(f[ok], c[ok]) / max(np.dot(f[ok], f[ok]), 1e-12))  # cost - 1 per unit fraction
    spec.bands["obstacle"] = (0.0, 9.0 / scale if scale > 0 else 0.5)
    return float(np.corrcoef(f[ok], c[ok])[0, 1])


def _fit_figures(sim: dict, slope_t, current_t, driven) -> dict:
    out = {}
    for name, t in (("slope", slope_t), ("current", current_t)):
        s = sim[name][driven]
        out[f"{name}_r"] = float(np.corrcoef(s, t[driven])[0, 1])
        out[f"{name}_rmse"] = float(np.sqrt(np.mean((s - t[driven]) ** 2)))
    return out


def _simulate(spec: TwinSpec, bare: bool = True) -> dict:
    """Per-edge raw readings of the twin without people nor benches (``bare``: nor trees).

    Benches are left out: the robot learns a waypoint's costs only on the trials it reaches
    it, i.e. with no bench there.
    """
    world = AldrichWorld(spec, twin_config(spec, n_pedestrians=0, truth_repeats=1), seed=0, bare=bare, benches=False)
    return world.truth_raw()


def _place_trees(spec: TwinSpec, obstacle_node: np.ndarray) -> np.ndarray:
    """Up to MAX_TREES trees on a ring around each waypoint, between the edge directions."""
    g, frame = spec.graph, spec.frame
    trees = []
    for i in range(g.n_nodes):
        k = int(min(MAX_TREES, round((obstacle_node[i] - 1.0) * TREES_PER_COST)))
        for m in range(k):
            ang = math.radians((22.5, 202.5, 112.5, 292.5)[m])
            d = frame.L @ np.array([-math.sin(ang), math.cos(ang)])  # grid direction -> metres
            p = g.xy[i] + TREE_RING_M * d / np.linalg.norm(d)
            trees.append((p[0], p[1], TREE_RADIUS_M))
    return np.asarray(trees, float).reshape(-1, 3)


def _walkway(g, obstacle_node: np.ndarray) -> np.ndarray:
    """The least-cost route (length x (11 - obstacle cost)) between the two farthest of the
    ten most obstacle-laden waypoints: where people walk.
    """
    from scipy.sparse.csgraph import dijkstra

    top = np.argsort(-obstacle_node, kind="stable")[:10]
    d = np.linalg.norm(g.xy[top][:, None] - g.xy[top][None], axis=-1)
    a, b = np.unravel_index(np.argmax(d), d.shape)
    s, t = int(top[a]), int(top[b])
    w = g.edge_length_m * (11.0 - np.clip(obstacle_node[g.edge_dst], 1, 10))
    _, pred = dijkstra(g.to_csr_matrix(w), indices=s, return_predecessors=True)
    path = [t]
    while path[-1] != s and pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    return np.ascontiguousarray(g.xy[path[::-1]], dtype=np.float64)


def make_aldrich(
    seed: int = 0,
    faults: SensorFaults | None = None,
    network=None,
    holdout=(),
    targets=None,
    per_edge: bool = False,
    **overrides,
) -> AldrichWorld:
    """The Aldrich Park twin world (``network``: a network pickle instead of the authors' data;
    ``holdout``, ``targets``, ``per_edge``: as :func:`build_twin`).

    Raises
    ------
    TwinDataError
        The authors' data is not here (the message says how to fetch it).

    Examples
    --------
    Skipped here: the fit needs the authors' ``fixed_wgts.pkl`` (``spikenav data fetch``) and takes seconds.

    >>> from spikenav.worlds.aldrich import make_aldrich
    >>> world = make_aldrich(seed=0, n_pedestrians=0)  # doctest: +SKIP
    >>> world.graph.n_nodes  # doctest: +SKIP
    243
    """
    spec = load_twin(network, holdout, targets, per_edge)
    return AldrichWorld(spec, twin_config(spec, **overrides), seed=seed, name="aldrich", faults=faults)
