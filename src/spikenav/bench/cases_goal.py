"""Benchmark cases of the goal-directed wave: corner-to-corner ``Model.plan`` on metric grid maps.

Three maps, each a metric model (a move costs its length times the cell cost,
:mod:`spikenav.formats.nav2.metric`) planned corner to corner by ``Model.plan`` (the goal-directed
wave, :mod:`spikenav.swp.grid.goal`): uniform free space, cell costs 1..10, and a Nav2
warehouse-shaped map at native size (1674 x 1006 cells, about 1.42 million free, racks and
aisles, Nav2's default inflation). Peers side by side, timed in turns with ours (thread CPU
time; wall time beside it): pyastar2d, scikit-image's ``MCP_Geometric``, scipy's Dijkstra and
python-tcod's ``Pathfinder``. Outside the
timed region: our route's delay cost equals scipy's Dijkstra on the same delays, and its float
cost is within 1% of scipy's on the float costs. The peers' own cost models differ (noted).
"""

from __future__ import annotations

import time

import numpy as np

from spikenav.bench import peers as peer_mod
from spikenav.bench.cases import case_result
from spikenav.bench.cases_maps import interleaved
from spikenav.bench.timing import timed

WAREHOUSE_SHAPE = (1006, 1674)  # rows, cols of Nav2's sample warehouse map
WAREHOUSE_RESOLUTION = 0.05


def metric_model(keep: np.ndarray, cost: np.ndarray, resolution: float = 1.0):
    """A metric grid model of the ``keep`` cells, entering a cell costing ``cost`` (per metre)."""
    from spikenav.core.layers import CostLayers
    from spikenav.formats.nav2.gridmodel import grid_graph
    from spikenav.model import Model

    g = grid_graph(keep, resolution)
    layers = CostLayers(g.n_edges, ())
    layers.add("cost", np.asarray(cost, np.float64)[g.rowcol[g.indices, 0], g.rowcol[g.indices, 1]])
    return Model(g, layers, meta={"costs": "metric"})


def warehouse_cells(shape=WAREHOUSE_SHAPE, seed: int = 0):
    """``(occupied, keep, cost)`` of a warehouse-shaped map: walls, rows of racks with aisles, a
    few pillars; inflated as Nav2 does by default (robot radius 0.22 m, inflation 0.55 m, scaling 10).
    """
    from spikenav.formats.nav2.inflation import Inflation

    rng = np.random.default_rng(seed)
    H, W = shape
    occ = np.zeros(shape, bool)
    occ[:4, :] = occ[-4:, :] = occ[:, :4] = occ[:, -4:] = True
    for top in range(60, H - 120, 110):  # rows of racks, 26 cells deep, with cross aisles
        for left in range(80, W - 200, 240):
            occ[top : top + 26, left : left + 190] = True
    for r, c in rng.integers(20, min(H, W) - 20, size=(40, 2)):
        occ[r : r + 6, c : c + 6] = True
    keep = ~occ
    keep, cost = Inflation(0.22, 0.55, 10.0).apply(occ, keep, np.ones(shape), WAREHOUSE_RESOLUTION)
    return occ, keep, cost


def _corner_nodes(model) -> tuple[int, int]:
    return 0, model.graph.n_nodes - 1  # row-major ids: the top-left-most and bottom-right-most free cells


def _tcod_path(tcod_path, icost, s, g):
    graph = tcod_path.SimpleGraph(cost=icost, cardinal=100, diagonal=141, greed=1)
    pf = tcod_path.Pathfinder(graph)
    pf.add_root(s)
    return pf.path_to(g)


def _peer_fns(cost_f32, keep, s_rc, g_rc, M, s_node, notes):
    """The installed peers' calls on one map (missing ones noted)."""
    from scipy.sparse.csgraph import dijkstra

    fns = {"scipy dijkstra": lambda: dijkstra(M, indices=s_node)}
    astar = peer_mod.load("pyastar2d")
    if astar is not None:
        w = np.where(keep, cost_f32, np.inf).astype(np.float32)
        fns["pyastar2d"] = lambda: peer_mod.astar_path(astar, w, s_rc, g_rc)
    sk = peer_mod.load("skimage")
    if sk is not None:
        mc = np.where(keep, cost_f32, -1.0).astype(np.float64)  # negative: impassable
        fns["skimage MCP_Geometric"] = lambda: sk.MCP_Geometric(mc, fully_connected=True).find_costs([s_rc], [g_rc])
    tc = peer_mod.load("tcod")
    if tc is not None:
        icost = np.where(keep, np.rint(cost_f32), 0).astype(np.int32)  # 0: impassable
        fns["tcod pathfinder"] = lambda: _tcod_path(tc, icost, s_rc, g_rc)
    for name in ("pyastar2d", "skimage", "tcod"):
        if peer_mod.load(name) is None:
            notes.append(f"{peer_mod.OPTIONAL[name]} not installed: skipped")
    return fns


def corner_case(
    name: str, keep: np.ndarray, cost: np.ndarray, resolution: float, target_ratio: float, what: str, reps: int
) -> dict:
    """Time corner-to-corner ``Model.plan`` on a metric model against the peers, in turns."""
    from scipy.sparse.csgraph import dijkstra

    model, build_s = timed(lambda: metric_model(keep, cost, resolution))
    s, g = _corner_nodes(model)
    s_rc, g_rc = (tuple(int(v) for v in model.graph.rowcol[k]) for k in (s, g))
    _, first = timed(lambda: model.plan(s, g))  # cost map, layout and query built once, untimed
    res = model.plan(s, g)
    cm = model.costmap(None)
    Md = model.graph.to_csr_matrix(cm.delays)
    Mf = model.graph.to_csr_matrix(cm.values)
    q = getattr(model._fast_default, "query", None)
    how = (
        "the CSR engine (a small map)"
        if q is None or not hasattr(q, "heuristic")
        else "goal-directed wave, octile heuristic"
        if q.heuristic
        else "goal-directed wave without heuristic, windows as wide as the least delay"
    )
    notes = [
        f"{what}; {model.graph.n_nodes:,} free cells of {keep.size:,}; corner to corner {s_rc} -> {g_rc}; "
        f"ours: Model.plan ({how}), {res.spikes:,} neurons fired; model build {build_s:.1f} s, first plan "
        f"{first:.1f} s, untimed"
    ]
    ours = lambda: model.plan(s, g)  # noqa: E731
    fns = _peer_fns(cost.astype(np.float32), keep, s_rc, g_rc, Mf, s, notes)
    # Every side is one single-threaded call: timed by the calling thread's CPU time, which leaves
    # out the time the shared machine gives other processes (a millisecond call preempted once
    # would otherwise count tens of milliseconds). The pyastar2d pair runs `reps` turns; the slow
    # whole-map peers (seconds each) three, each with ours in the same turns.
    head = {"ours": ours, **({"pyastar2d": fns.pop("pyastar2d")} if "pyastar2d" in fns else {})}
    tm = interleaved(head, repeats=reps, clock=time.thread_time_ns)
    wall = interleaved(head, repeats=reps)
    slow = interleaved({"ours": ours, **fns}, repeats=3, clock=time.thread_time_ns) if fns else {}
    tm.update({k: v for k, v in slow.items() if k != "ours"})
    d_best = dijkstra(Md, indices=s)[g]
    f_best = dijkstra(Mf, indices=s)[g]
    ok = bool(res.delay_cost == int(d_best) and f_best <= res.normalized_cost * (1 + 1e-12) <= 1.01 * f_best + 1e-9)
    notes.append(
        f"route cost: ours {res.delay_cost} delay units = scipy Dijkstra on the same delays {int(d_best)}; "
        f"float cost {res.normalized_cost:.4f} vs scipy's float optimum {f_best:.4f} "
        f"({100 * (res.normalized_cost / f_best - 1):+.3f}%)"
    )
    notes.append(
        "peers' cost models: pyastar2d the cell entered (no sqrt 2 on diagonals), MCP_Geometric "
        "length x mean of the two cells, tcod 100 / 141 x the cell entered (integer), scipy the same "
        "float metric costs as ours (single-source, the whole map)"
    )
    peers = {k: v.median for k, v in tm.items() if k != "ours"}
    ratio = tm["ours"].median / peers["pyastar2d"] if "pyastar2d" in peers else None
    extra = {f"ratio_{k.split()[0]}": tm["ours"].median / v for k, v in peers.items()}
    if "pyastar2d" in wall:
        extra["wall_ratio_pyastar2d"] = wall["ours"].median / wall["pyastar2d"].median
        notes.append(
            f"wall time (the same turns): ours {wall['ours'].median * 1e3:.2f} ms, pyastar2d "
            f"{wall['pyastar2d'].median * 1e3:.2f} ms ({extra['wall_ratio_pyastar2d']:.3f}x)"
        )
    return case_result(
        name,
        tm["ours"],
        peers,
        "pyastar2d" if "pyastar2d" in peers else None,
        f"Model.plan <= {target_ratio}x pyastar2d; route cost = scipy's",
        bool(ok and (ratio is None or ratio <= target_ratio)),
        notes,
        verified=ok,
        build_s=build_s,
        spikes=res.spikes,
        **extra,
    )


def case_goal_uniform(ctx) -> dict:
    """Corner-to-corner goal-directed plan on uniform free space (1000 x 1000 cells, 60 x 60 with ``--quick``)."""
    side = 60 if ctx.quick else 1000
    keep = np.ones((side, side), bool)
    return corner_case(
        "goal uniform",
        keep,
        np.ones((side, side)),
        1.0,
        0.5,
        f"{side}x{side} uniform free space",
        3 if ctx.quick else 31,
    )


def case_goal_varied(ctx) -> dict:
    """Corner-to-corner goal-directed plan on random cell costs 1..10 (1000 x 1000 cells, 60 x 60 quick)."""
    side = 60 if ctx.quick else 1000
    cost = np.random.default_rng(ctx.seed).integers(1, 11, size=(side, side)).astype(np.float64)
    return corner_case(
        "goal varied",
        np.ones((side, side), bool),
        cost,
        1.0,
        0.35,
        f"{side}x{side} cell costs 1..10",
        3 if ctx.quick else 9,
    )


def case_goal_warehouse(ctx) -> dict:
    """Corner-to-corner goal-directed plan on the Nav2 warehouse-shaped map (racks, aisles, inflation)."""
    shape = (100, 167) if ctx.quick else WAREHOUSE_SHAPE
    _, keep, cost = warehouse_cells(shape, ctx.seed)
    return corner_case(
        "goal warehouse",
        keep,
        cost,
        WAREHOUSE_RESOLUTION,
        0.5,
        f"Nav2 warehouse-shaped map {shape[1]}x{shape[0]} at {WAREHOUSE_RESOLUTION} m, racks and "
        "aisles, "
        "inflated as Nav2's defaults (robot radius 0.22 m, inflation radius 0.55 m, scaling 10)",
        3 if ctx.quick else 9,
    )


GOAL_CASES = {"goal uniform": case_goal_uniform, "goal varied": case_goal_varied, "goal warehouse": case_goal_warehouse}
