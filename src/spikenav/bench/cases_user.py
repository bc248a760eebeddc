"""Benchmark case on the user's own map: ``spikenav bench --model MAP.yaml|M.npz``.

The map is a Nav2 map (its YAML, imported as ``import-map`` would) or any model file (an
imported map or route graph, a learned park). The query runs from the first waypoint to the
waypoint farthest from it in cost (found untimed by scipy), so it crosses the whole map.
``Model.plan`` is timed in turns with the peers that answer the same question on the same
integer delays: igraph's point-to-point Dijkstra (stops at the goal), scipy's single-source
Dijkstra (the whole map), and on grids with one cost per cell pyastar2d. Each peer's route
cost is checked against ours outside the timed region.
"""

from __future__ import annotations

import numpy as np

from spikenav.bench import peers as peer_mod
from spikenav.bench.cases import case_result, skipped
from spikenav.bench.timing import timed

NAME = USER_CASE_NAME = "your map"


def case_user_map(ctx) -> dict:
    """Plan on the user's map (``bench --model``) from waypoint 0 to the farthest reachable one, against peers."""
    from scipy.sparse.csgraph import dijkstra

    from spikenav.bench.cases_maps import interleaved
    from spikenav.formats.nav2.gridmodel import cell_costs
    from spikenav.report.mapimage import imported_kind

    if ctx.user_map is None:
        return skipped(NAME, "", "no map given (spikenav bench --model MAP.yaml|M.npz)")
    path, model, build_s = ctx.user_map
    g = model.graph
    cm = model.costmap(None)
    csr = g.to_csr_matrix(cm.delays.astype(np.float64))
    s = 0
    dist = dijkstra(csr, indices=s)
    reach = np.isfinite(dist)
    if reach.sum() < 2:
        return skipped(NAME, "", f"{path}: nothing is reachable from the first waypoint")
    t = int(np.argmax(np.where(reach, dist, -1)))
    _, first = timed(lambda: model.plan(s, t))
    res = model.plan(s, t)
    fns = {"ours": lambda: model.plan(s, t), "scipy dijkstra": lambda: dijkstra(csr, indices=s)}
    checks = {"scipy dijkstra": lambda: int(round(dijkstra(csr, indices=s)[t]))}
    ig = peer_mod.load("igraph")
    if ig is not None:
        G = peer_mod.igraph_graph(ig, g.edge_src, g.edge_dst, g.n_nodes, cm.delays)
        fns["igraph"] = lambda: peer_mod.igraph_path(G, s, t)
        checks["igraph"] = lambda: int(cm.delays[g.path_edges(peer_mod.igraph_path(G, s, t))].sum())
    astar = peer_mod.load("pyastar2d")
    grid_per_cell = False
    if astar is not None and g.is_grid() and not model.metric:  # metric delays differ by step (maps.metric)
        _, grid_per_cell = cell_costs(model, cm.layers)
        if grid_per_cell:  # one delay per cell: pyastar2d's weight of entering it (inf: no waypoint)
            w = np.full(g.shape, np.inf, np.float32)
            w[g.rowcol[g.indices, 0], g.rowcol[g.indices, 1]] = cm.delays
            a, b = tuple(int(v) for v in g.rowcol[s]), tuple(int(v) for v in g.rowcol[t])
            if not np.isfinite(w[a]):
                w[a] = 1.0  # a start cell nothing enters (never costed)
            fns["pyastar2d"] = lambda: peer_mod.astar_path(astar, w, a, b)

            def astar_cost():
                p = np.asarray(peer_mod.astar_path(astar, w, a, b))
                return int(w[p[1:, 0], p[1:, 1]].sum())

            checks["pyastar2d"] = astar_cost
    reps = 3 if ctx.quick else 9
    tm = interleaved(fns, repeats=reps)
    ok = all(fn() == res.delay_cost for fn in checks.values())
    peers = {k: tm[k].median for k in fns if k != "ours"}
    main = "pyastar2d" if "pyastar2d" in peers else ("igraph" if "igraph" in peers else "scipy dijkstra")
    kind = {"map": "Nav2 map", "route graph": "route graph"}.get(imported_kind(model) or "", "model")
    notes = [
        f"{path}: {kind}, {g.n_nodes} waypoints, {g.n_edges} edges, layers "
        f"{', '.join(cm.layers)} (loaded in {build_s:.2f} s untimed; first plan {first:.3f} s untimed)",
        f"ours: Model.plan from waypoint {s} to the farthest reachable one, {t} (delay cost "
        f"{res.delay_cost}, {res.spikes} neurons fire); peers on the same integer delays: "
        + ", ".join(f"{k} {peers[k] * 1e3:.2f} ms" for k in peers)
        + f"; same route cost: {ok}",
    ]
    if astar is not None and g.is_grid() and not grid_per_cell:
        notes.append(
            "pyastar2d skipped: the map's in-edges of a cell differ (pyastar2d takes one cost per cell"
            + ("; metric costs: a diagonal step costs sqrt 2 times a straight one)" if model.metric else ")")
        )
    return case_result(
        NAME,
        tm["ours"],
        peers,
        main,
        "",
        None,
        notes,
        build_s=build_s,
        verified=bool(ok),
        **{f"ratio_{k.replace(' ', '_')}": tm["ours"].median / v for k, v in peers.items()},
    )
