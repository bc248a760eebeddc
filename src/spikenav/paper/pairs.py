"""Which (start, goal) pairs Table II evaluates: every ordered pair at a grid distance, or a sample.

The paper's "grid distance" is the Chebyshev distance of rows and columns on a grid map; on other
graphs (route graphs) it is the fewest edges of a route, direction ignored, so that ``>= 2``
means "not joined by an edge" on both.
"""

from __future__ import annotations

import numpy as np

from spikenav.core.errors import QueryError

#: Largest map whose ordered pairs are all evaluated pair by pair (25 million pairs); larger maps are
#: sampled (``--pairs``) or evaluated from shortest-path trees (``evaluate --scheduler``).
MAX_ALL_PAIRS_NODES = 5_000


def _hops(graph, sources: np.ndarray) -> np.ndarray:
    """(len(sources), n) fewest edges between nodes, direction ignored (inf: not connected)."""
    from scipy.sparse.csgraph import shortest_path

    return shortest_path(
        graph.to_csr_matrix(np.ones(graph.n_edges)),
        directed=False,
        unweighted=True,
        indices=np.asarray(sources, np.int64),
    )


def pair_distance(graph, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The distance the pair filter uses: Chebyshev grid steps on a grid map (the paper's "grid
    distance"), and on other graphs (route graphs) the fewest edges of a route, direction ignored
    (inf if none), so that ``>= 2`` means "not joined by an edge" on both.
    """
    a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
    if graph.is_grid():
        return graph.grid_distance(a, b)
    src, inv = np.unique(a, return_inverse=True)
    return _hops(graph, src)[inv, b]


def all_pairs(graph, min_grid_distance: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Ordered pairs ``(starts, goals)`` at distance ``>= min_grid_distance`` (:func:`pair_distance`).

    Parameters
    ----------
    graph : WaypointGraph
        Grid maps use the Chebyshev distance of rows and columns; other graphs count edges.
    min_grid_distance : int
        The paper's Table II: 2 (57086 pairs on its learned map).

    Returns
    -------
    (ndarray, ndarray)
        Start and goal node ids (int64), row-major.

    Raises
    ------
    QueryError
        If ``min_grid_distance`` is below 1 (a pair would be a waypoint and itself) or no pair
        is that far apart.

    Examples
    --------
    >>> from spikenav import WaypointGraph
    >>> from spikenav.paper import all_pairs
    >>> starts, goals = all_pairs(WaypointGraph.grid(4, 4, 5.0))
    >>> len(starts)  # of 16 * 15 ordered pairs, those not next to each other
    156
    """
    if int(min_grid_distance) < 1:
        raise QueryError(f"the minimum grid distance must be >= 1, got {min_grid_distance}")
    if graph.n_nodes > MAX_ALL_PAIRS_NODES:
        raise QueryError(
            f"this map has {graph.n_nodes} waypoints: all {graph.n_nodes * (graph.n_nodes - 1)} ordered "
            f"pairs are too many to evaluate one by one; sample some (evaluate --pairs N), or evaluate "
            f"them all from shortest-path trees (evaluate --scheduler serial)"
        )
    if graph.is_grid():
        rc = graph.rowcol.astype(np.int32)  # row blocks: no n x n x 2 temporary
        far = np.empty((graph.n_nodes, graph.n_nodes), bool)
        for i in range(0, graph.n_nodes, 512):
            far[i : i + 512] = np.max(np.abs(rc[i : i + 512, None, :] - rc[None, :, :]), axis=-1) >= int(
                min_grid_distance
            )
    else:
        far = _hops(graph, np.arange(graph.n_nodes)) >= int(min_grid_distance)
    s, g = np.nonzero(far)
    if s.size == 0:
        raise QueryError(f"no pair of waypoints is at grid distance >= {min_grid_distance} on this map")
    return s.astype(np.int64), g.astype(np.int64)


def sample_pairs(graph, n_pairs: int, min_grid_distance: int = 2, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n_pairs`` ordered pairs drawn uniformly (seeded) among those at distance
    ``>= min_grid_distance`` (:func:`pair_distance`), for maps too large for :func:`all_pairs`.
    """
    rng = np.random.default_rng(seed)
    S, G, got, tries = [], [], 0, 0
    while got < n_pairs and tries < 50:
        a = rng.integers(0, graph.n_nodes, 4 * n_pairs + 16)
        b = rng.integers(0, graph.n_nodes, 4 * n_pairs + 16)
        ok = pair_distance(graph, a, b) >= int(min_grid_distance)
        S.append(a[ok])
        G.append(b[ok])
        got += int(ok.sum())
        tries += 1
    if got == 0:
        raise QueryError(f"no pair of waypoints is at grid distance >= {min_grid_distance} on this map")
    return np.concatenate(S)[:n_pairs].astype(np.int64), np.concatenate(G)[:n_pairs].astype(np.int64)
