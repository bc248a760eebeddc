"""All-pairs SWP paths from one batch of full waves (for Table II and benchmarks).

A full wave from each distinct start (:func:`spikenav.swp.event.engine.batch_waves`, parallel over
starts) gives every first-spike time and causal parent; each pair's path is then read out with
the causal or the legacy trace-back, exactly as :class:`~spikenav.planners.swp.SWPPlanner`
does for a single query (a full wave and a wave stopped at the goal agree on every neuron that
fired by the goal's time step, and both readouts only look at those).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from spikenav.core.arrays import IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import PathBatch, as_pairs, check_nodes, emit_path, run_two_pass
from spikenav.planners._tree import batch_from_parents
from spikenav.swp.event import engine as swp_engine
from spikenav.swp.readout import legacy_trace


# Written out, not shared: the batch tail (row_of_pair, S, G, lens, flat, offsets, write) of every two-pass
# batch kernel (_astar_core, _tree); numba takes the arrays one by one.
@njit(cache=True, parallel=True)
def _legacy_many(
    indptr: IntArray,
    indices: IntArray,
    rowcol: IntArray,
    T: IntArray,
    row_of_pair: IntArray,
    S: IntArray,
    G: IntArray,
    lens: IntArray,
    flat: IntArray,
    offsets: IntArray,
    write: bool,
) -> None:
    n = T.shape[1]
    npairs = S.shape[0]
    nchunk = min(npairs, 256)
    # Written out, not shared: the chunked prange loop of every batch kernel (_astar_core, _tree,
    # _swp_batch); each thread's scratch and each pair's work differ, and a prange body cannot be passed in.
    for c in prange(nchunk):
        out = np.empty(n + 1, np.int64)
        for q in range(c, npairs, nchunk):
            if T[row_of_pair[q], G[q]] < 0:
                k = 0
            elif S[q] == G[q]:
                out[0] = S[q]
                k = 1
            else:
                k = legacy_trace(indptr, indices, rowcol, T[row_of_pair[q]], S[q], G[q], out)
                if k < 0:
                    k = 0
            emit_path(flat, offsets, lens, q, out, k, write)


def swp_plan_many(
    graph: WaypointGraph,
    costmap: CostMap,
    starts: npt.ArrayLike,
    goals: npt.ArrayLike | None = None,
    readout: str = "causal",
) -> PathBatch:
    """SWP paths for many pairs (empty path: the goal never fires).

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Its integer ``delays`` are the synaptic delays.
    readout : {"causal", "legacy"}
    """
    if readout not in ("causal", "legacy"):
        raise ValueError(f"unknown readout {readout!r}")
    S, G = as_pairs(starts, goals)
    if not len(S):
        return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
    check_nodes(graph, S.min(), S.max(), G.min(), G.max())
    uniq, inv = np.unique(S, return_inverse=True)
    T, P = swp_engine.batch_waves(graph.indptr, graph.indices, costmap.delays, uniq, graph.edge_length_m)
    inv = inv.astype(np.int64)
    if readout == "causal":
        P = P.copy()
        # a parent array that never reaches the goal (goal did not fire) must yield no path
        unreached = T[inv, G] < 0
        batch = batch_from_parents(P, inv, S, G)
        if np.any(unreached):
            paths = batch.paths()
            batch = PathBatch.from_paths([np.zeros(0, np.int64) if u else p for p, u in zip(paths, unreached)])
        return batch
    indptr = np.ascontiguousarray(graph.indptr, np.int64)
    indices = np.ascontiguousarray(graph.indices, np.int64)
    rowcol = np.ascontiguousarray(graph.rowcol, np.int64)
    dummy = np.zeros(1, np.int64)
    return run_two_pass(
        lambda lens: _legacy_many(indptr, indices, rowcol, T, inv, S, G, lens, dummy, dummy, False),
        lambda flat, offsets: _legacy_many(indptr, indices, rowcol, T, inv, S, G, dummy, flat, offsets, True),
        len(S),
    )
