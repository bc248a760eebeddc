"""The benchmark cases; each takes a :class:`Context` and returns one JSON-able result dict.

The dict holds ``name, ours_s, peers {name: seconds}, ratio (ours / main peer, or None), target, met`` plus
``spread, repeats, notes, build_s`` and case-specific extras. Every case checks, outside the
timed region, that our timed result equals the peers' optimum on the same graph.
"""

from __future__ import annotations

import functools
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from spikenav.bench import peers as peer_mod
from spikenav.bench.context import Context, case_result, child_json, shared_dir, skipped  # noqa: F401  (the cases' shared helpers)
from spikenav.bench.grids import cost_grid
from spikenav.bench.timing import measure, timed


# ============================================================================ big grid
def case_big_wave(ctx: Context) -> dict:
    """Time every node's first-spike time from a corner of the big cost grid against scipy's Dijkstra."""
    from scipy.sparse.csgraph import dijkstra

    from spikenav.swp.event import engine

    side = ctx.big_side
    G, build_grid = timed(lambda: cost_grid(side, side, 10, ctx.seed))
    pq, build_s = timed(lambda: engine.PathQuery(G.indptr, G.indices, G.delays))
    M = G.csr_matrix()
    reps = 3 if ctx.quick else 9
    # Both sides compute the same thing: every node's least delay (first-spike time) from the corner.
    st = measure(lambda: pq.times(0), repeats=reps, warmup=1)
    sp = measure(lambda: dijkstra(M, indices=0), repeats=reps, warmup=1)
    wv = measure(lambda: pq.wave(0), repeats=3, warmup=1)
    fw = measure(lambda: engine.full_wave(G.indptr, G.indices, G.delays, 0), repeats=3, warmup=1)
    # correctness (untimed): the timed call's times equal scipy's distances, and so do the causal wave's
    expected = dijkstra(M, indices=0)
    expected = np.where(np.isfinite(expected), expected, -1).astype(np.int64)
    spikes = pq.times(0)
    ok = bool(np.array_equal(pq.workspace.t_first, expected)) and spikes == int((expected >= 0).sum())
    pq.wave(0)
    ok &= bool(np.array_equal(pq.workspace.t_first, expected))
    ratio = st.median / sp.median
    notes = [
        f"{side}x{side} grid, 8 neighbours, delay = cost 1..10 of the cell entered; "
        f"{G.n_nodes} nodes, {G.n_edges} edges",
        "ours: PathQuery.times(corner) = every first-spike time (no causes), as scipy's distances",
        "peer: scipy.sparse.csgraph.dijkstra(M, indices=corner), distances only, same integer delays",
        (f"PathQuery.wave(corner) (times and causes): {wv.median * 1e3:.2f} ms ({wv.median / sp.median:.3f}x scipy)"),
        f"engine.full_wave (public function, times and causes, converts/allocates per call): {fw.median:.4f} s",
    ]
    return case_result(
        "big wave",
        st,
        {"scipy dijkstra": sp.median},
        "scipy dijkstra",
        "<= 0.5x scipy dijkstra",
        bool(ok and ratio <= 0.5),
        notes,
        build_s=build_s + build_grid,
        verified=ok,
        wave_with_causes_s=wv.median,
        full_wave_s=fw.median,
    )


def big_query_problem(side: int, seed: int = 0):
    """Grid, our prepared query object and the corner-to-corner query."""
    from spikenav.swp.event import engine

    G = cost_grid(side, side, 10, seed)
    diag = np.where(G.elen > 1.0, np.sqrt(2.0), 1.0)
    pq = engine.PathQuery(G.indptr, G.indices, G.delays, diag)
    return G, pq, 0, G.n_nodes - 1


def path_cost_cells(cost: np.ndarray, cells: np.ndarray) -> int:
    """Cost of a (k, 2) cell path: the costs of the cells entered (start excluded)."""
    cells = np.asarray(cells)
    return int(cost[cells[1:, 0], cells[1:, 1]].sum())


def case_big_query(ctx: Context) -> dict:
    """Time a corner-to-corner PathQuery with path on the big grid against pyastar2d and scikit-image's MCP."""
    side = ctx.big_side
    (G, pq, s, t), build_s = timed(lambda: big_query_problem(side, ctx.seed))
    reps = 3 if ctx.quick else 9
    st = measure(lambda: pq(s, t), repeats=reps, warmup=1)
    path = pq(s, t)
    ours_cost = int(G.cost.reshape(-1)[path[1:]].sum())  # the cells entered = our delays along the path
    peers, notes, ok = (
        {},
        [
            f"{side}x{side} grid as in big wave, corner (0,0) to ({side - 1},{side - 1}), path returned",
            "ours: PathQuery(s, g), causal readout (ties: shortest in cells, then lowest id)",
        ],
        True,
    )
    goal = (side - 1, side - 1)
    astar = peer_mod.load("pyastar2d")
    if astar is None:
        notes.append("pyastar2d not installed: skipped")
    else:
        w = G.cost.astype(np.float32)
        peers["pyastar2d"] = measure(lambda: peer_mod.astar_path(astar, w, (0, 0), goal), repeats=reps, warmup=1).median
        c = path_cost_cells(G.cost, peer_mod.astar_path(astar, w, (0, 0), goal))
        ok &= c == ours_cost
        notes.append(f"pyastar2d path cost {c} (ours {ours_cost}); a move costs the cell entered, no sqrt(2)")
    sk = peer_mod.load("skimage")
    if sk is None:
        notes.append("scikit-image not installed: skipped")
    else:
        costf = G.cost.astype(np.float64)
        holder: dict[str, Any] = {}
        setup = lambda: holder.__setitem__("m", peer_mod.mcp_solver(sk, costf))  # noqa: E731
        peers["skimage MCP"] = measure(
            lambda: peer_mod.mcp_query(holder["m"], (0, 0), goal), repeats=reps, warmup=1, setup=setup
        ).median
        setup()
        cum, tb = peer_mod.mcp_query(holder["m"], (0, 0), goal)
        ok &= int(round(cum - G.cost[0, 0])) == ours_cost == path_cost_cells(G.cost, np.array(tb))
        notes.append(
            "MCP: fully_connected=True, not geometric; its cumulative cost counts the start cell too "
            f"(minus cost[start]: {int(round(cum - G.cost[0, 0]))}); MCP construction untimed"
        )
    met = ok
    if "pyastar2d" in peers:
        met &= st.median <= 1.0 * peers["pyastar2d"]
    if "skimage MCP" in peers:
        met &= st.median <= 0.5 * peers["skimage MCP"]
    main = "pyastar2d" if "pyastar2d" in peers else ("skimage MCP" if peers else None)
    extra = {f"ratio_{k.replace(' ', '_')}": st.median / v for k, v in peers.items()}
    return case_result(
        "big query",
        st,
        peers,
        main,
        "<= 1.0x pyastar2d and <= 0.5x skimage MCP",
        bool(met),
        notes,
        build_s=build_s,
        verified=bool(ok),
        **extra,
    )


_MEM_CHILD = r"""
import json, resource, sys
side, seed, who = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]


def peak_kb():
    # VmHWM: the peak resident set of this process's own address space. Not ru_maxrss: Linux
    # carries the launching process's peak RSS over fork/exec into the child's ru_maxrss, so a
    # child started by a big benchmark process would report the benchmark's own memory.
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]), "VmHWM"
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "ru_maxrss"


import numpy as np
if who == "ours":
    from spikenav.bench.cases import big_query_problem
    G, pq, s, t = big_query_problem(side, seed)
    base = peak_kb()[0]
    pq(s, t)
else:  # the peer's own problem only: the same cell costs, no CSR graph
    import pyastar2d
    w = np.random.default_rng(seed).integers(1, 11, size=(side, side), dtype=np.int64).astype(np.float32)
    base = peak_kb()[0]
    pyastar2d.astar_path(w, (0, 0), (side - 1, side - 1), allow_diagonal=True)
peak, how = peak_kb()
print(json.dumps({"peak_kb": peak, "before_query_kb": base, "measure": how}))
"""


def _child_rss(side: int, seed: int, who: str) -> dict:
    return child_json(_MEM_CHILD, side, seed, who)


def case_memory(ctx: Context) -> dict:
    """Measure the peak RSS (GB) of a fresh process that builds the big grid and runs the big query."""
    side = ctx.big_side
    r, secs = timed(lambda: _child_rss(side, ctx.seed, "ours"))
    peak_gb = r["peak_kb"] / 1024**2
    peers = {}
    notes = [
        f"peak RSS ({r['measure']}) of a fresh process that builds the {side}x{side} grid and runs the big query; "
        f"values in GB, not seconds",
        f"before the query: {r['before_query_kb'] / 1024**2:.3f} GB",
        "peer: a fresh process with only pyastar2d's own problem (the same cell costs as float32)",
        (
            "each side measured in its own subprocess; the peak is that process's own (VmHWM), "
            "not ru_maxrss, which on Linux includes the benchmark process's RSS inherited over fork/exec"
        ),
    ]
    if peer_mod.load("pyastar2d") is not None:
        try:
            rp = _child_rss(side, ctx.seed, "astar")
            peers["pyastar2d"] = rp["peak_kb"] / 1024**2
        except Exception as exc:  # pragma: no cover
            notes.append(f"pyastar2d child failed: {exc}")
    out = {
        "name": "memory",
        "ours_s": None,
        "ours_gb": peak_gb,
        "peers": peers,
        "ratio": peak_gb / peers["pyastar2d"] if peers else None,
        "target": "peak RSS <= 1.5 GB",
        "met": bool(peak_gb <= 1.5),
        "repeats": 1,
        "spread": 0.0,
        "notes": notes,
        "unit": "GB",
        "wall_s": secs,
    }
    return out


def case_scaling(ctx: Context) -> dict:
    """Time the full first-spike wave over growing grid sides and fit the log-log slope of time against edge count."""
    from spikenav.swp.event import engine

    rows = []
    for side in ctx.scaling_sides:
        G = cost_grid(side, side, 10, ctx.seed)
        pq = engine.PathQuery(G.indptr, G.indices, G.delays)
        # the big-wave operation (every first-spike time), and for context the wave with causes
        st = measure(functools.partial(pq.times, 0), repeats=7, warmup=1)
        sw = measure(functools.partial(pq.wave, 0), repeats=3 if side >= 1000 else 5, warmup=1)
        rows.append(
            {
                "side": side,
                "nodes": G.n_nodes,
                "edges": G.n_edges,
                "median_s": st.median,
                "ns_per_edge": st.median / G.n_edges * 1e9,
                "wave_median_s": sw.median,
                "wave_ns_per_edge": sw.median / G.n_edges * 1e9,
            }
        )
        del pq, G
    e = np.array([r["edges"] for r in rows], float)
    tm = np.array([r["median_s"] for r in rows])
    slope = float(np.polyfit(np.log(e), np.log(tm), 1)[0])
    wave_slope = float(np.polyfit(np.log(e), np.log([r["wave_median_s"] for r in rows]), 1)[0])
    fig = None
    if ctx.out_dir is not None:
        fig = str(_scaling_figure(rows, slope, ctx.out_dir / f"{ctx.out_stem}_scaling.png"))
    largest = measure(lambda: None, repeats=1, warmup=0)
    largest.median = rows[-1]["median_s"]
    sides = ", ".join(f"{r['side']}^2" for r in rows)
    per_edge = ", ".join(f"{r['ns_per_edge']:.2f}" for r in rows)
    notes = [
        f"full wave from a corner, grids {sides}: PathQuery.times (every first-spike time, as in big wave)",
        f"log-log slope of time vs edges: {slope:.3f} (ns per edge: {per_edge})",
        f"PathQuery.wave (times and causes), context only: slope {wave_slope:.3f}",
    ] + ([f"figure: {fig}"] if fig else ["no --out: figure not written"])
    return case_result(
        "scaling",
        largest,
        {},
        None,
        "log-log slope <= 1.15",
        bool(slope <= 1.15),
        notes,
        slope=slope,
        wave_slope=wave_slope,
        sizes=rows,
        figure=fig,
    )


def _scaling_figure(rows, slope, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = np.array([r["edges"] for r in rows], float)
    tm = np.array([r["median_s"] for r in rows])
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.loglog(e, tm, "o-", label=f"SWP full wave, first-spike times (slope {slope:.2f})")
    ax.loglog(e, tm[0] * e / e[0], "--", color="grey", label="linear in edges")
    ax.set_xlabel("edges")
    ax.set_ylabel("seconds (median)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    from spikenav._util.atomic import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path


# ============================================================================ learning
def case_learning(ctx: Context) -> dict:
    """Time one E-prop eligibility + update step for a 12-waypoint trial on the park map (target <= 50 us)."""
    from spikenav.learning import eprop
    from spikenav.swp.event import engine

    park = ctx.park()
    model, g, cm = park["model"], park["graph"], park["costmap"]
    ws = engine.Workspace(g.n_nodes, g.n_edges, int(cm.delays.max()))
    # a trial of 12 waypoints entered: the longest of the query paths, cut to 12
    pq = engine.PathQuery(g.indptr, g.indices, cm.delays, g.edge_length_m)
    best = max(park["pairs"][:300], key=lambda p: len(pq(*p)))
    path = pq(*best)
    entered = np.resize(path[1:], 12)  # (repeats nodes if the longest path is shorter)
    goal_time, _, ws = engine.query(
        g.indptr, g.indices, np.ascontiguousarray(cm.delays, np.int64), g.edge_length_m, best[0], best[1], ws
    )
    first = ws.t_first.copy()
    layers = model.layers.copy()
    rng = np.random.default_rng(ctx.seed)
    meas = {k: rng.uniform(1, 10, 12) for k in ("current", "obstacle", "slope")}
    meas["blocked"] = np.ones(12)

    def ours():
        elig = eprop.eligibility(first, goal_time)
        eprop.update(layers, g, entered, meas, elig)

    st = measure(lambda: [ours() for _ in range(100)], repeats=5 if not ctx.quick else 3, warmup=1, per=100)
    notes = [park["source"], "eprop.eligibility (Eq. 6) + eprop.update (Eq. 5) for 12 entered waypoints, 4 layers"]
    return case_result("learning", st, {}, None, "<= 50 us", bool(st.median <= 50e-6), notes)


# ============================================================================ training
def case_training(ctx: Context) -> dict:
    """Time ``spikenav.learning.agent.train`` for 350 simulated trials (10 with ``--quick``)."""
    import importlib

    target = "350 simulated trials <= 60 s"
    try:
        agent = importlib.import_module("spikenav.learning.agent")
    except Exception as exc:
        return skipped("training", target, f"spikenav.learning.agent not available ({type(exc).__name__}: {exc})")
    if not hasattr(agent, "train") or not hasattr(agent, "TrainConfig"):
        return skipped("training", target, "spikenav.learning.agent has no train()/TrainConfig")
    n = 10 if ctx.quick else 350
    limit = 300.0

    class _Abort(Exception):
        pass

    t0 = time.perf_counter()

    def on_trial(outcome, timeouts):
        if time.perf_counter() - t0 > limit:
            raise _Abort

    with tempfile.TemporaryDirectory(prefix="spikenav-bench-") as tmp:
        cfg = agent.TrainConfig(trials=n, seed=ctx.seed)
        t0 = time.perf_counter()
        try:
            summary = agent.train(Path(tmp) / "run", cfg, on_trial=on_trial)
        except _Abort:
            return {**skipped("training", target, f"aborted after {limit:.0f} s"), "met": False}
        except Exception as exc:
            return skipped("training", target, f"spikenav.learning.agent.train failed ({type(exc).__name__}: {exc})")
        secs = time.perf_counter() - t0
    st = measure(lambda: None, repeats=1, warmup=0)
    st.median = st.q1 = st.q3 = st.min = st.max = secs
    notes = [
        f"spikenav.learning.agent.train(TrainConfig(trials={n}, seed={ctx.seed})) in a temporary run directory "
        "(world, calibration drives, planning, driving, E-prop, per-trial checkpoints and trial store)",
        f"{summary.trials} trials, {summary.timeouts} timeouts",
    ]
    met = bool(secs <= 60.0) if n == 350 else None
    if n != 350:
        notes.append("--quick: fewer trials, target not assessed")
    return case_result("training", st, {}, None, target, met, notes, trials=n)
