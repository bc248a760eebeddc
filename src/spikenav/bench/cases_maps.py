"""Benchmark cases of large maps: the grid-native engine, an imported Nav2 map, replanning.

Our side and its peers are timed in turns (:func:`interleaved`), so that the shared machine's
load falls on both alike. Every case times what users call (``Model.plan`` on a model) as the headline where there is
one, with the inner kernel beside it, and checks outside the timed region that both sides
found the same optimum. Sizes shrink with ``--quick``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from spikenav.bench import peers as peer_mod
from spikenav.bench.cases import case_result
from spikenav.bench.timing import measure, timed


def interleaved(fns: dict, repeats: int = 9, warmup: int = 1, setups: dict | None = None, clock=None) -> dict:
    """Time several functions in turns (in balanced orders) so that each sees the same machine load;
    returns ``{name: Stats}`` (seconds per call, as :func:`~spikenav.bench.timing.measure`).

    ``clock``: a nanosecond clock (default ``time.perf_counter_ns``, wall time); with
    ``time.thread_time_ns`` the CPU time of the calling thread, which leaves out the time the
    shared machine gives other processes (for single-threaded calls).
    """
    from spikenav.bench.timing import balanced_orders, stats_of

    clock = clock or time.perf_counter_ns
    setups = setups or {}
    for _ in range(warmup):
        for k, fn in fns.items():
            if k in setups:
                setups[k]()
            fn()
    samples: dict[str, list[float]] = {k: [] for k in fns}
    items = list(fns.items())
    orders = balanced_orders(len(items))  # each side after every other side equally often
    for r in range(max(1, repeats)):
        for j in orders[r % len(orders)]:
            k, fn = items[j]
            if k in setups:
                setups[k]()
            t0 = clock()
            fn()
            samples[k].append((clock() - t0) / 1e9)
    return {k: stats_of(v) for k, v in samples.items()}


def big_side(ctx) -> int:
    """Side of the large-map cases' square grid: 1000, or 60 with ``--quick``."""
    return 60 if ctx.quick else 1000


def cell_cost(side: int, seed: int) -> np.ndarray:
    """The big cases' map: integer cell costs 1..10 (the same draw as :func:`~spikenav.bench.grids.cost_grid`)."""
    return np.random.default_rng(seed).integers(1, 11, size=(side, side), dtype=np.int64)


def grid_model(cost: np.ndarray):
    """A model whose single layer ``cost`` is the cost of the cell each edge enters."""
    from spikenav.core.layers import CostLayers
    from spikenav.formats.nav2.gridmodel import grid_graph
    from spikenav.model import Model

    g = grid_graph(np.ones(cost.shape, bool), 1.0)
    layers = CostLayers(g.n_edges, ())
    layers.add("cost", cost.reshape(-1)[g.indices].astype(np.float64))
    return Model(g, layers)


def _astar_cost(cost, path) -> int:
    p = np.asarray(path)
    return int(cost[p[1:, 0], p[1:, 1]].sum())


def _plan_vs_pyastar2d(name: str, st, kern, peers: dict, ok: bool, notes: list, build_s: float) -> dict:
    """The result of a ``Model.plan`` case timed against pyastar2d (when installed): target 0.35x."""
    ratio = st.median / peers["pyastar2d"] if peers else None
    extra = {"kernel_s": kern.median}
    if peers:
        extra.update(ratio_pyastar2d=ratio, ratio_kernel=kern.median / peers["pyastar2d"])
    return case_result(
        name,
        st,
        peers,
        "pyastar2d" if peers else None,
        "Model.plan <= 0.35x pyastar2d",
        bool(ok and (ratio is None or ratio <= 0.35)),
        notes,
        build_s=build_s,
        verified=bool(ok),
        **extra,
    )


# ============================================================================ grid query
def case_grid_query(ctx) -> dict:
    """Time ``Model.plan`` and its grid kernel corner to corner on random cell costs against pyastar2d."""
    side = big_side(ctx)
    cost = cell_cost(side, ctx.seed)
    model, build_s = timed(lambda: grid_model(cost))
    s, t = 0, side * side - 1
    reps = 3 if ctx.quick else 9
    _, plan_build = timed(lambda: model.plan(s, t))  # builds the cost map and the grid engine once
    gq = model.planner("swp").query
    astar = peer_mod.load("pyastar2d")
    w = cost.astype(np.float32)
    fns = {"ours": lambda: model.plan(s, t), "kernel": lambda: gq(s, t)}
    if astar is not None:
        fns["pyastar2d"] = lambda: peer_mod.astar_path(astar, w, (0, 0), (side - 1, side - 1))
    timed_all = interleaved(fns, repeats=reps)
    st, kern = timed_all["ours"], timed_all["kernel"]
    res = model.plan(s, t)
    from scipy.sparse.csgraph import dijkstra

    best = dijkstra(model.graph.to_csr_matrix(model.costmap(None).delays), indices=s)[t]
    peers, notes, ok = {}, [], res.delay_cost == int(best) and res.nodes[0] == s and res.nodes[-1] == t
    notes.append(
        f"{side}x{side} cell costs 1..10, corner to corner; ours: Model.plan(s, g) (PlanResult with path, "
        f"costs, spikes, synaptic events, first-spike times) on the grid engine ({type(gq).__name__})"
    )
    notes.append(
        f"inner kernel {type(gq).__name__}(s, g) (wave + causal path): {kern.median * 1e3:.2f} ms; "
        f"model build {build_s:.2f} s, first plan (cost map + layout) {plan_build:.2f} s, untimed"
    )
    if astar is None:
        notes.append("pyastar2d not installed: skipped")
    else:
        peers["pyastar2d"] = timed_all["pyastar2d"].median
        c = _astar_cost(cost, peer_mod.astar_path(astar, w, (0, 0), (side - 1, side - 1)))
        ok &= c == res.delay_cost
        notes.append(f"pyastar2d: path only, cost {c} (ours {res.delay_cost})")
    return _plan_vs_pyastar2d("grid query", st, kern, peers, bool(ok), notes, build_s)


# ============================================================================ full wave
def case_grid_wave(ctx) -> dict:
    """Time the grid engine's every-node first-spike times from a corner against scipy's Dijkstra on the same delays."""
    from scipy.sparse.csgraph import dijkstra

    from spikenav.swp.grid import GridLayout, GridQuery

    side = big_side(ctx)
    cost = cell_cost(side, ctx.seed)
    gq, build_s = timed(lambda: GridQuery(GridLayout.from_cell_costs(cost)))
    model = grid_model(cost)
    M = model.graph.to_csr_matrix(model.costmap("cost").delays)
    reps = 3 if ctx.quick else 9
    tm = interleaved(
        {"ours": lambda: gq.times(0), "scipy": lambda: dijkstra(M, indices=0), "wave": lambda: gq.wave(0)}, repeats=reps
    )
    st, sp, wv = tm["ours"], tm["scipy"], tm["wave"]
    expected = dijkstra(M, indices=0)
    expected = np.where(np.isfinite(expected), expected, -1).astype(np.int64)
    gq.times(0)
    ok = bool(np.array_equal(gq.first_spike(), expected))
    gq.wave(0)
    ok &= bool(np.array_equal(gq.first_spike(), expected))
    ratio = st.median / sp.median
    notes = [
        f"{side}x{side} cell costs 1..10, every first-spike time from the corner",
        "ours: GridQuery.times(corner) on the grid engine (built from the cell costs, no CSR)",
        "peer: scipy.sparse.csgraph.dijkstra(M, indices=corner), distances only, same integer delays (CSR)",
        f"GridQuery.wave(corner) (times; causes are read afterwards, for a goal's path): {wv.median * 1e3:.2f} ms "
        f"({wv.median / sp.median:.3f}x scipy)",
    ]
    return case_result(
        "grid wave",
        st,
        {"scipy dijkstra": sp.median},
        "scipy dijkstra",
        "<= 0.2x scipy dijkstra",
        bool(ok and ratio <= 0.2),
        notes,
        build_s=build_s,
        verified=ok,
        wave_with_causes_s=wv.median,
    )


# ============================================================================ scaling
def _slope(cells, seconds) -> float:
    return float(np.polyfit(np.log(np.asarray(cells, float)), np.log(np.asarray(seconds, float)), 1)[0])


def case_grid_scaling(ctx) -> dict:
    """Full waves on 100² .. 4000²: the least-squares slope of log(time) against log(cells).

    Every size is timed 9 times, the sizes in turns (so a change of the machine's load falls on
    all of them), and each size's median is fitted. The fit uses the calling thread's CPU time
    (the wave is one single-threaded compiled call): on the shared 2-core machine, wall time also
    counts the time other processes are given, which falls mostly on the long waves and tilts the
    slope. The wall-time slope is reported beside it.
    """
    from spikenav.swp.grid import GridLayout, GridQuery

    sides = (30, 60, 120) if ctx.quick else (100, 200, 500, 1000, 2000, 4000)
    queries = {side: GridQuery(GridLayout.from_cell_costs(cell_cost(side, ctx.seed))) for side in sides}
    reps = 3 if ctx.quick else 9
    calls = {side: (lambda q=q: q.times(0)) for side, q in queries.items()}
    cpu = interleaved(calls, repeats=reps, clock=time.thread_time_ns)
    wall = interleaved(calls, repeats=reps, warmup=0)
    del queries
    rows = [
        {
            "side": side,
            "cells": side * side,
            "median_s": cpu[side].median,
            "wall_median_s": wall[side].median,
            "ns_per_cell": cpu[side].median / side**2 * 1e9,
        }
        for side in sides
    ]
    cells = [r["cells"] for r in rows]
    slope = _slope(cells, [r["median_s"] for r in rows])
    wall_slope = _slope(cells, [r["wall_median_s"] for r in rows])
    largest = measure(lambda: None, repeats=1, warmup=0)
    largest.median = rows[-1]["median_s"]
    per_cell = ", ".join(f"{r['ns_per_cell']:.1f}" for r in rows)
    grids = ", ".join(f"{s}^2" for s in sides)
    notes = [
        f"full wave from a corner (GridQuery.times) on {grids} cell-cost grids, {reps} runs per size, sizes in "
        "turns; fit: least squares of log(median time) on log(cells)",
        f"log-log slope of thread CPU time vs cells: {slope:.3f} (ns per cell: {per_cell}); "
        f"of wall time: {wall_slope:.3f}",
    ]
    return case_result(
        "grid scaling",
        largest,
        {},
        None,
        "log-log slope <= 1.1",
        bool(slope <= 1.1),
        notes,
        slope=slope,
        wall_slope=wall_slope,
        sizes=rows,
    )


# ============================================================================ imported map
def nav2_test_map(directory: Path, side: int, seed: int) -> Path:
    """A map_server map written as a Nav2 user would have it: scale mode PGM, walls, unknown border."""
    from PIL import Image

    rng = np.random.default_rng(seed)
    x = rng.integers(150, 256, (side, side)).astype(np.uint8)  # free to mid-occupancy
    for _ in range(max(side // 25, 2)):  # walls with gaps
        r = int(rng.integers(side // 10, side - side // 10))
        x[r, : side - side // 5] = 0
        c = int(rng.integers(side // 10, side - side // 10))
        x[side // 5 :, c] = 0
    x[0, :] = 255
    x[:, 0] = 255
    x[-1, :] = 255
    x[:, -1] = 255
    Image.fromarray(x, "L").save(directory / "map.pgm")
    (directory / "map.yaml").write_text(
        "image: map.pgm\nmode: scale\nresolution: 0.05\norigin: [-25.0, -25.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return directory / "map.yaml"


def case_map_query(ctx) -> dict:
    """Time ``Model.plan`` corner to corner on a Nav2 map (``model_from_map``) against pyastar2d."""
    from spikenav.model import model_from_map

    side = big_side(ctx)
    with tempfile.TemporaryDirectory(prefix="spikenav-map-") as tmp:
        y = nav2_test_map(Path(tmp), side, ctx.seed)
        # one delay per cell (the cost of the cell entered), as pyastar2d's weights: the metric default
        # costs diagonals sqrt 2 (that case is bench goal-*)
        model, build_s = timed(lambda: model_from_map(y, costs="cell"))
    g = model.graph
    s, t = g.node((0, 0)), g.node((side - 1, side - 1))
    reps = 3 if ctx.quick else 9
    _, first = timed(lambda: model.plan(s, t))
    res = model.plan(s, t)
    gq = model.planner("swp").query
    astar = peer_mod.load("pyastar2d")
    w = np.full((side, side), np.inf, np.float32)  # the map's grid (g.shape)
    if astar is not None:
        cm = model.costmap(None)
        w[g.rowcol[g.indices, 0], g.rowcol[g.indices, 1]] = cm.delays  # the same integer delay per cell
        w[0, 0] = 1.0
    fns = {"ours": lambda: model.plan(s, t), "kernel": lambda: gq(s, t)}
    if astar is not None:
        fns["pyastar2d"] = lambda: peer_mod.astar_path(astar, w, (0, 0), (side - 1, side - 1))
    tm = interleaved(fns, repeats=reps)
    st, kern = tm["ours"], tm["kernel"]
    notes = [
        f"Nav2 map {side}x{side} (scale PGM with walls), read by spikenav.formats.nav2.model_from_map "
        f"({g.n_nodes} nodes, {build_s:.2f} s untimed); ours: Model.plan corner to corner, grid engine "
        f"({type(gq).__name__}); first plan {first:.2f} s untimed",
        f"inner kernel {type(gq).__name__}(s, g): {kern.median * 1e3:.2f} ms; {res.spikes} neurons fire "
        f"before the goal ({100 * res.spikes / g.n_nodes:.0f}% of the map)",
    ]
    peers, ok = {}, True
    if astar is not None:
        peers["pyastar2d"] = tm["pyastar2d"].median
        p = np.asarray(peer_mod.astar_path(astar, w, (0, 0), (side - 1, side - 1)))
        c = int(w[p[1:, 0], p[1:, 1]].sum())
        ok &= c == res.delay_cost
        notes.append(f"pyastar2d on the same per-cell delays (inf = no node): path cost {c} (ours {res.delay_cost})")
    else:
        notes.append("pyastar2d not installed: skipped")
    return _plan_vs_pyastar2d("map query", st, kern, peers, bool(ok), notes, build_s)
