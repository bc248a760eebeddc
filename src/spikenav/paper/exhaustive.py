"""Exhaustive evaluation on large maps: every ordered pair, split by source nodes into chunks.

Table II (:func:`spikenav.paper.evaluation.evaluate_pairs`) traces and scores one path per
pair; on a 200 x 200 map (1.6e9 ordered pairs) that is far too slow and too big. For planners
whose answers from one start form a shortest-path *tree* (the SWP's causal readout of one full
wave, Dijkstra, the Naive shortest route), the length, normalized cost and delay cost of the
path to every target follow from the tree in O(n) per source: ``acc[v] = acc[parent[v]] +
w(parent[v], v)``, which adds the edges in path order exactly as
:meth:`~spikenav.planners._common.PathBatch.score` does, so every per-pair value is the same
float. Each source gives one row of sums over its targets at Chebyshev distance >=
``min_grid_distance`` (count, sums of length, cost, delay cost and of their squares,
unreachable count); a chunk of sources is one task (in-process or on Dask workers).

Merging is schedule-independent: every per-source row is computed by one sequential loop, and
the rows are combined with :func:`math.fsum` (exactly rounded), so the totals do not depend on
the chunk size, on the order chunks finish, or on the workers: serial and distributed runs give
bit-identical numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.paper.tree_sums import COLUMNS, chunk_sums
from spikenav.sweep.scheduler import require_distributed

#: Planners whose paths from one start form a tree computed once per source.
TREE_PLANNERS = ("swp", "dijkstra", "naive")

DEFAULT_CHUNK = 64


class ExhaustiveError(SpikenavError, ValueError):
    """A planner without a per-source tree, or bad settings for the exhaustive evaluation."""


def _at_least(value, low: int, what: str) -> None:
    """Refuse a setting below ``low`` (one :class:`ExhaustiveError` naming it)."""
    if int(value) < low:
        raise ExhaustiveError(f"{what} must be >= {low}, got {value}")


def check_planners(planners: Sequence[str]) -> tuple[str, ...]:
    """Check that every planner has a per-source tree.

    Parameters
    ----------
    planners : sequence of str

    Returns
    -------
    tuple of str

    Raises
    ------
    ExhaustiveError
        No planner, or one that is not in :data:`TREE_PLANNERS`.
    """
    planners = tuple(planners)
    if not planners:
        raise ExhaustiveError("give at least one planner")
    for p in planners:
        if p not in TREE_PLANNERS:
            raise ExhaustiveError(
                f"exhaustive evaluation supports the tree planners {', '.join(TREE_PLANNERS)}; "
                f"{p!r} plans pair by pair (evaluate it with `spikenav evaluate --model` on a smaller map)"
            )
    return planners


def map_arrays(graph, costmap) -> dict:
    """The plain arrays a chunk task needs (cheap to ship to workers).

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap

    Returns
    -------
    dict
        ``indptr``, ``indices``, ``rowcol``, ``elen`` (edge metres), ``values``, ``delays``.
    """
    return {
        "indptr": np.ascontiguousarray(graph.indptr, np.int64),
        "indices": np.ascontiguousarray(graph.indices, np.int64),
        "rowcol": np.ascontiguousarray(graph.rowcol, np.int64),
        "elen": np.ascontiguousarray(graph.edge_length_m, np.float64),
        "values": np.ascontiguousarray(costmap.values, np.float64),
        "delays": np.ascontiguousarray(costmap.delays, np.int64),
    }


def chunk_rows(arrays: dict, planner: str, sources: np.ndarray, min_grid_distance: int = 2) -> np.ndarray:
    """Per-source sums of one planner for one chunk of sources: the task every scheduler runs.

    Parameters
    ----------
    arrays : dict
        From :func:`map_arrays`.
    planner : str
        One of :data:`TREE_PLANNERS`.
    sources : int array
        Source node ids of the chunk.
    min_grid_distance : int
        Targets closer than this (Chebyshev) are left out.

    Returns
    -------
    ndarray, shape (len(sources), len(COLUMNS))
        One row per source, columns :data:`COLUMNS`; a pure function of the arguments.

    Raises
    ------
    ExhaustiveError
        ``planner`` has no per-source tree.
    """
    from spikenav.planners._tree import dijkstra_trees
    from spikenav.swp.event import engine

    check_planners([planner])
    a = arrays
    sources = np.ascontiguousarray(sources, np.int64)
    n = len(a["indptr"]) - 1
    if planner == "swp":
        t_first, parents = engine.batch_waves(a["indptr"], a["indices"], a["delays"], sources, a["elen"])
        reached = t_first >= 0
    else:
        w1, w2 = (a["values"], a["elen"]) if planner == "dijkstra" else (a["elen"], a["values"])
        parents = np.empty((len(sources), n), np.int64)
        dist = np.empty((len(sources), n))
        if len(sources):
            dijkstra_trees(a["indptr"], a["indices"], w1, w2, sources, parents, dist)
        reached = np.isfinite(dist)
    out = np.zeros((len(sources), len(COLUMNS)))
    if len(sources):
        chunk_sums(
            a["indptr"],
            a["indices"],
            a["rowcol"],
            a["elen"],
            a["values"],
            a["delays"],
            sources,
            np.ascontiguousarray(parents),
            np.ascontiguousarray(reached),
            int(min_grid_distance),
            out,
        )
    return out


def merge_rows(rows: np.ndarray) -> dict:
    """Table-II-style means and sds from per-source rows.

    Parameters
    ----------
    rows : ndarray, shape (k, len(COLUMNS))
        Per-source rows from :func:`chunk_rows`, in any order.

    Returns
    -------
    dict
        ``n, length_m, normalized_cost, delay_cost, length_m_sd, normalized_cost_sd, unreachable``;
        the sums are exactly rounded (:func:`math.fsum`), so the row order does not matter.
    """
    rows = np.asarray(rows, np.float64)
    n = int(round(math.fsum(rows[:, 0]))) if len(rows) else 0
    s = {c: math.fsum(rows[:, i]) for i, c in enumerate(COLUMNS)} if len(rows) else {c: 0.0 for c in COLUMNS}

    def mean(col):
        return s[col] / n if n else math.nan

    def sd(col, sq):
        if n < 2:
            return math.nan
        m = s[col] / n
        return math.sqrt(max(0.0, (s[sq] - n * m * m) / (n - 1)))

    return {
        "n": n,
        "length_m": mean("sum_length_m"),
        "normalized_cost": mean("sum_normalized_cost"),
        "delay_cost": mean("sum_delay_cost"),
        "length_m_sd": sd("sum_length_m", "sum_length_m_sq"),
        "normalized_cost_sd": sd("sum_normalized_cost", "sum_normalized_cost_sq"),
        "unreachable": int(round(s["unreachable"])),
    }


def source_chunks(n_nodes: int, chunk_size: int = DEFAULT_CHUNK) -> list[np.ndarray]:
    """Source ids ``0..n-1`` in consecutive chunks.

    Parameters
    ----------
    n_nodes : int
    chunk_size : int
        Sources per chunk (the last may be shorter).

    Returns
    -------
    list of int arrays

    Raises
    ------
    ExhaustiveError
        ``chunk_size < 1``.
    """
    _at_least(chunk_size, 1, "chunk size")
    ids = np.arange(int(n_nodes), dtype=np.int64)
    return [ids[i : i + int(chunk_size)] for i in range(0, len(ids), int(chunk_size))]


def evaluate_exhaustive(
    graph,
    costmap,
    planners: Sequence[str] = TREE_PLANNERS,
    min_grid_distance: int = 2,
    chunk_size: int = DEFAULT_CHUNK,
    client=None,
    on_chunk: Callable[[int, int], None] | None = None,
) -> dict:
    """Every ordered pair at Chebyshev distance >= ``min_grid_distance``, per tree planner.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Searched (SWP delays, Dijkstra values) and scored on.
    planners : sequence of str
        Any of :data:`TREE_PLANNERS`.
    min_grid_distance : int
        As :func:`spikenav.paper.evaluation.all_pairs`.
    chunk_size : int
        Sources per task.
    client : distributed.Client, optional
        Run the chunks on this Dask client; ``None`` runs them in this process, in order.
    on_chunk : callable, optional
        ``on_chunk(done, total)`` after each finished chunk (progress bars).

    Returns
    -------
    dict
        planner -> ``{n, length_m, normalized_cost, delay_cost, length_m_sd, normalized_cost_sd,
        unreachable}`` (the means/sds of ``evaluate_pairs`` on the same pairs), plus ``"_meta"``.

    Raises
    ------
    ExhaustiveError
        A planner that is not a tree planner, or a bad chunk size / distance.
    """
    planners = check_planners(planners)
    _at_least(min_grid_distance, 1, "min grid distance")  # a pair is two waypoints; start = goal is no query
    chunks = source_chunks(graph.n_nodes, chunk_size)
    arrays = map_arrays(graph, costmap)
    jobs = [(p, i) for p in planners for i in range(len(chunks))]
    parts: dict = {}
    total = len(jobs)
    if client is None:
        for done, (p, i) in enumerate(jobs, 1):
            parts[(p, i)] = chunk_rows(arrays, p, chunks[i], min_grid_distance)
            if on_chunk:
                on_chunk(done, total)
    else:
        as_completed = require_distributed().as_completed
        shared = client.scatter(arrays, broadcast=True)
        futures = {
            client.submit(chunk_rows, shared, p, chunks[i], int(min_grid_distance), pure=False, retries=2): (p, i)
            for p, i in jobs
        }
        for done, fut in enumerate(as_completed(futures), 1):
            parts[futures[fut]] = fut.result()
            if on_chunk:
                on_chunk(done, total)
    out = {p: merge_rows(np.concatenate([parts[(p, i)] for i in range(len(chunks))])) for p in planners}
    out["_meta"] = {
        "n_nodes": int(graph.n_nodes),
        "n_pairs": int(out[planners[0]]["n"] + out[planners[0]]["unreachable"]),
        "min_grid_distance": int(min_grid_distance),
        "chunk_size": int(chunk_size),
        "n_chunks": len(chunks),
        "layers": list(costmap.layers),
        "delay_resolution": int(costmap.delay_resolution),
        "method": "per-source shortest-path tree sums, merged with math.fsum (schedule-independent)",
    }
    return out


def synthetic_model(grid: int, seed: int = 0):
    """A ``grid x grid`` model with seeded random costs, for reproducible large-map evaluations.

    Parameters
    ----------
    grid : int
        Rows and columns (>= 2).
    seed : int
        Seed of the costs: each layer's cost of entering a cell is uniform in [1, 10].

    Returns
    -------
    Model

    Raises
    ------
    ExhaustiveError
        ``grid < 2``.
    """
    from spikenav.core.layers import STANDARD_LAYERS
    from spikenav.model import Model

    _at_least(grid, 2, "--grid")
    model = Model.grid(
        int(grid), int(grid), meta={"source": "spikenav synthetic", "grid": int(grid), "seed": int(seed)}
    )
    rng = np.random.default_rng(int(seed))
    dst = model.graph.indices
    for name in STANDARD_LAYERS:
        model.layers[name] = rng.uniform(1.0, 10.0, model.graph.n_nodes)[dst]
    return model
