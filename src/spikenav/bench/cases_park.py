"""The park benchmark cases: the public plan call and its peers, ``spikenav plan`` as a process,
the reference dynamics and Table II, all on the park map (the authors' learned network when it is
here, fetched or in ``../shared``, else a generated 17 x 17 map). See :mod:`spikenav.bench.cases`.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from spikenav.bench import peers as peer_mod
from spikenav.bench.context import Context, Park, case_result, child_env, shared_dir  # noqa: F401
from spikenav.bench.timing import measure, measure_interleaved, paired_ratio, timed

_PARK_TARGET = "Model.plan <= 1.5x inner PathQuery, <= 0.25x scipy single-source, <= 0.5x igraph point-to-point"


@dataclass
class _QuerySides:
    """The sides of the park query: what each calls on a chunk of pair indices, and what it computes."""

    fns: dict[str, Callable[[range], object]]
    computes: dict[str, str]
    ig_graph: Any = None  # the igraph peer's graph, None without igraph
    nx_graph: Any = None  # the networkx peer's graph, None without networkx


def _query_sides(
    park: Park,
    pairs: list[tuple[int, int]],
    cells: list[tuple[Any, Any]],
    pq: Callable[[int, int], npt.NDArray[np.int64]],
    M: Any,
) -> _QuerySides:
    from scipy.sparse.csgraph import dijkstra

    model, g, cm = park["model"], park["graph"], park["costmap"]
    sides = _QuerySides(
        fns={
            "Model.plan": lambda r: [model.plan(*cells[i]) for i in r],
            "PathQuery": lambda r: [pq(*pairs[i]) for i in r],
            "scipy dijkstra": lambda r: [dijkstra(M, indices=pairs[i][0]) for i in r],
        },
        computes={
            "Model.plan": "ours, the public call: Model.plan((r, c), (r, c)) = wave until the goal fires, causal "
            "path, PlanResult (delay cost, normalized cost, length, first spikes)",
            "PathQuery": "ours, inner kernel: engine.PathQuery(s, g) = wave until the goal fires + causal path "
            "(node ids)",
            "scipy dijkstra": "peer, whole single-source wave: scipy.sparse.csgraph.dijkstra(M, indices=s), every "
            "distance, no path",
        },
    )
    ig = peer_mod.load("igraph")
    if ig is not None:
        G = sides.ig_graph = peer_mod.igraph_graph(ig, g.edge_src, g.edge_dst, g.n_nodes, cm.delays)
        sides.fns["igraph"] = lambda r: [peer_mod.igraph_path(G, *pairs[i]) for i in r]
        sides.computes["igraph"] = (
            "peer, point to point: igraph Graph.get_shortest_path(s, t, weights) (C core), "
            "Dijkstra stopping at the goal, node path"
        )
    nx = peer_mod.load("networkx")
    if nx is not None:
        NX = sides.nx_graph = peer_mod.networkx_graph(nx, g.edge_src, g.edge_dst, cm.delays)
        sides.fns["networkx astar"] = lambda r: [nx.astar_path(NX, *pairs[i], weight="weight") for i in r]
        sides.fns["networkx bidirectional"] = lambda r: [
            nx.bidirectional_dijkstra(NX, *pairs[i], weight="weight") for i in r
        ]
        sides.computes["networkx astar"] = "peer, point to point: networkx.astar_path (no heuristic), stops at the goal"
        sides.computes["networkx bidirectional"] = (
            "peer, point to point: networkx.bidirectional_dijkstra, two searches until they meet"
        )
    return sides


def _query_verified(
    park: Park,
    pairs: list[tuple[int, int]],
    cells: list[tuple[Any, Any]],
    pq: Callable[[int, int], npt.NDArray[np.int64]],
    M: Any,
    sides: _QuerySides,
) -> bool:
    """Untimed: every side's path has the least total delay (scipy's distance), and the public call
    returns the inner query's path with its scores.
    """
    from scipy.sparse.csgraph import dijkstra

    model, g, cm = park["model"], park["graph"], park["costmap"]
    G, NX = sides.ig_graph, sides.nx_graph
    nx = peer_mod.load("networkx") if NX is not None else None
    ok = True
    for (s, t), (a, b) in list(zip(pairs, cells))[:200]:
        d = int(dijkstra(M, indices=s)[t])
        r = model.plan(a, b)
        path = pq(s, t).tolist()
        ok &= r.nodes == path and r.delay_cost == d == int(cm.delays[g.path_edges(path)].sum())
        ok &= r.path[0] == a and r.path[-1] == b and abs(r.normalized_cost - cm.values[g.path_edges(path)].sum()) < 1e-9
        if G is not None:
            ok &= int(cm.delays[g.path_edges(peer_mod.igraph_path(G, s, t))].sum()) == d
        if nx is not None:
            ok &= int(cm.delays[g.path_edges(nx.astar_path(NX, s, t, weight="weight"))].sum()) == d
            ok &= int(nx.bidirectional_dijkstra(NX, s, t, weight="weight")[0]) == d
    return bool(ok)


def case_park_query(ctx: Context) -> dict[str, Any]:
    """The public call ``Model.plan(start, goal)`` on the park: the headline, with the inner
    ``PathQuery`` beside it and point-to-point and single-source peers on the same delays.
    """
    from spikenav.swp.event import engine

    park = ctx.park()
    g, cm, pairs = park["graph"], park["costmap"], park["pairs"]
    pairs = pairs[:200] if ctx.quick else pairs
    cells = [(g.cell(s), g.cell(t)) for s, t in pairs]
    (pq, build_s) = timed(lambda: engine.PathQuery(g.indptr, g.indices, cm.delays, g.edge_length_m))
    M = g.to_csr_matrix(cm.delays)
    sides = _query_sides(park, pairs, cells, pq, M)
    # every side runs the same chunks of pairs, taking turns chunk by chunk (measure_interleaved)
    idx = [range(a, min(a + 25, len(pairs))) for a in range(0, len(pairs), 25)]
    st = measure_interleaved(sides.fns, repeats=5 if ctx.quick else 15, per=len(pairs), chunks=idx)
    ours, inner = st["Model.plan"], st["PathQuery"]
    ok = _query_verified(park, pairs, cells, pq, M, sides)
    peers = {k: v.median for k, v in st.items() if k not in ("Model.plan", "PathQuery")}
    # ratios: median over rounds of the two sides' times in the same round (paired)
    ratio_inner = paired_ratio(st, "Model.plan", "PathQuery")
    ratio_scipy = paired_ratio(st, "Model.plan", "scipy dijkstra")
    ratio_igraph = paired_ratio(st, "Model.plan", "igraph") if "igraph" in peers else None
    met = bool(ok and ratio_inner <= 1.5 and ratio_scipy <= 0.25 and (ratio_igraph is None or ratio_igraph <= 0.5))
    notes = [
        park["source"],
        f"{len(pairs)} random pairs at grid distance >= 2, integer delays of layers "
        "current,obstacle,slope,blocked; the sides take turns every 25 pairs (interleaved) and a round "
        "is all the pairs; ratios are the median over rounds of the two sides' times in the same round",
        *[f"{k}: {v}" for k, v in sides.computes.items()],
        f"inner PathQuery {inner.median * 1e6:.2f} us; public call / inner = {ratio_inner:.2f} "
        f"(best round of each: {ours.min / inner.min:.2f}, {ours.min * 1e6:.2f} us / {inner.min * 1e6:.2f} us)",
        f"public call / scipy single-source = {ratio_scipy:.3f}"
        + (f"; public call / igraph point-to-point = {ratio_igraph:.3f}" if ratio_igraph is not None else ""),
    ]
    if sides.ig_graph is None:
        notes.append("igraph not installed: skipped")
    if sides.nx_graph is None:
        notes.append("networkx not installed: skipped")
    if not ok:
        notes.append("MISMATCH between our paths and the optimum")
    main = "igraph" if "igraph" in peers else "scipy dijkstra"
    out = case_result(
        "park query",
        ours,
        peers,
        main,
        _PARK_TARGET,
        met,
        notes,
        build_s=build_s + park["build_s"],
        verified=ok,
        inner_s=inner.median,
        ratio_inner=ratio_inner,
        ratio_scipy=ratio_scipy,
        ratio_igraph=ratio_igraph,
        computes=sides.computes,
        inner_stats=inner.to_dict(),
    )
    out["ratio"] = ratio_igraph if ratio_igraph is not None else ratio_scipy  # paired, as the target
    return out


_PLAN_CHILD = "import sys; from spikenav.cli.main import main; sys.exit(main(sys.argv[1:]))"


def case_plan_command(ctx: Context) -> dict:
    """``spikenav plan`` as a user runs it: a whole process (start, imports, model file, plan, JSON)."""
    park = ctx.park()
    model, g, pairs = park["model"], park["graph"], park["pairs"]
    reps = 3 if ctx.quick else 7
    env = child_env()
    with tempfile.TemporaryDirectory(prefix="spikenav-bench-") as tmp:
        path = model.save(Path(tmp) / "park.npz")
        s, t = pairs[0]
        argv = [
            "plan",
            "--model",
            str(path),
            "--start",
            "{},{}".format(*g.cell(s)),
            "--goal",
            "{},{}".format(*g.cell(t)),
            "--json",
        ]

        def run(args):
            out = subprocess.run([sys.executable, "-c", *args], capture_output=True, text=True, env=env, timeout=300)
            if out.returncode != 0:
                raise RuntimeError(out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "failed")
            return out.stdout

        doc = json.loads(run([_PLAN_CHILD, *argv]))  # also warms the numba cache
        st = measure(lambda: run([_PLAN_CHILD, *argv]), repeats=reps, warmup=0)
        bare = measure(lambda: run(["import numpy, scipy"]), repeats=reps, warmup=1)
    ok = doc["path"][0] == list(g.cell(s)) and doc["delay_cost"] == model.plan(s, t).delay_cost
    notes = [
        park["source"],
        f"ours: a new process running `spikenav plan --model park.npz --start "
        f"{g.cell(s)} --goal {g.cell(t)} --json` (interpreter start, imports, model file, plan, JSON)",
        "context: a new process that only imports numpy and scipy",
        "the plan call itself is the park query case's headline",
    ]
    return case_result(
        "plan command",
        st,
        {"python -c 'import numpy, scipy'": bare.median},
        None,
        "context only (process start dominates)",
        None,
        notes,
        verified=bool(ok),
    )


def case_park_reference(ctx: Context) -> dict:
    """Time the literal time-stepped SWP (Eqs. 1-4) on park pairs; goal times checked against Dijkstra."""
    from scipy.sparse.csgraph import dijkstra

    from spikenav.swp import dynamics

    park = ctx.park()
    g, cm = park["graph"], park["costmap"]
    pairs = park["pairs"][: 20 if ctx.quick else 100]
    ip, ind, dl = g.indptr, g.indices, np.ascontiguousarray(cm.delays, np.int64)

    def ours():
        for s, t in pairs:
            dynamics.simulate(ip, ind, dl, s, t)

    st = measure(ours, repeats=3 if ctx.quick else 5, warmup=1, per=len(pairs))
    M = g.to_csr_matrix(cm.delays)
    ok = all(dynamics.simulate(ip, ind, dl, s, t).first_spike[t] == dijkstra(M, indices=s)[t] for s, t in pairs[:50])
    notes = [park["source"], "literal time-stepped Eqs. 1-4 (swp.dynamics.simulate), goal first-spike ends the run"]
    return case_result(
        "park reference",
        st,
        {},
        None,
        "median <= 1 ms",
        bool(ok and st.median <= 1e-3),
        notes,
        build_s=park["build_s"],
        verified=bool(ok),
    )


def case_table2(ctx: Context) -> dict:
    """Time the park's all-pairs Table II metrics in one kernel, checked against scipy's all-pairs Dijkstra."""
    from scipy.sparse.csgraph import dijkstra

    from spikenav.bench.kernels import all_pairs_metrics

    park = ctx.park()
    g, cm = park["graph"], park["costmap"]

    def ours():
        return all_pairs_metrics(g.indptr, g.indices, cm.delays, g.edge_length_m, cm.values, g.rowcol, 2)

    res = ours()  # warm-up (and compile)
    st = measure(ours, repeats=3 if ctx.quick else 5, warmup=0)
    M = g.to_csr_matrix(cm.delays)
    sp = measure(lambda: dijkstra(M, return_predecessors=True), repeats=3, warmup=1)
    dist = dijkstra(M)
    okm = res["hops"] >= 0
    ok = bool(np.array_equal(res["delay"][okm], dist[okm].astype(np.int64)))
    notes = [
        park["source"],
        f"{res['pairs']} ordered pairs at grid distance >= 2, causal readout",
        f"mean length {res['mean_length_m']:.2f} m, mean normalized cost {res['mean_normalized_cost']:.2f}",
        "ours: batch of full waves (parallel over sources) + trace + metrics in one numba kernel",
        "peer (context only): scipy all-pairs dijkstra with predecessors, no paths or metrics",
    ]
    return case_result(
        "Table II",
        st,
        {"scipy dijkstra all-pairs": sp.median},
        None,
        "<= 1 s end to end",
        bool(ok and st.median <= 1.0),
        notes,
        build_s=park["build_s"],
        verified=ok,
        pairs=res["pairs"],
        mean_length_m=res["mean_length_m"],
        mean_normalized_cost=res["mean_normalized_cost"],
    )
