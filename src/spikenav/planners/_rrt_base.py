"""What the two RRT* planners share: the per-pair random stream, the queries and the batch driver.

``rrtstar`` (textbook) and ``rrtstar_legacy`` (the authors' released code) differ only in their
compiled query loop. Both draw from a splitmix64 stream keyed by the planner's seed (through
:class:`numpy.random.Generator`) and the (start, goal) pair, so ``plan`` and ``plan_many``
give the same path for a pair and a batch does not depend on thread scheduling.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.core.arrays import FloatArray, IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import PathBatch, as_pairs, check_nodes, no_path, trace_to
from spikenav.planners.base import PlanResult, make_result

#: A batch's path buffer: one row of node ids per pair.
Int32Array = npt.NDArray[np.int32]

#: Bytes of the path buffer one batch call fills (int32 node ids, one row per pair).
_BATCH_BUFFER_BYTES = 8 << 20


@njit(cache=True, inline="always")
def splitmix(state: np.uint64) -> tuple[np.uint64, np.uint64]:
    """One splitmix64 step: ``(new_state, output)``."""
    state = (state + np.uint64(0x9E3779B97F4A7C15)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = state
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return state, z


@njit(cache=True, inline="always")
def uniform(state: np.uint64) -> tuple[np.uint64, float]:
    """The next draw as a float in [0, 1) (the top 53 bits): ``(new_state, u)``."""
    state, r = splitmix(state)
    return state, (r >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def pair_key(base: np.uint64, start: int, goal: int, n: int) -> np.uint64:
    """The initial state of the random stream of the pair ``(start, goal)``."""
    s = np.uint64(base) ^ (np.uint64(start * n + goal) * np.uint64(0x9E3779B97F4A7C15))
    s, z = splitmix(s)
    return z


@njit(cache=True, inline="always")
def store_path(parent: IntArray, start: int, goal: int, joined: bool, out: IntArray, buf: Int32Array, q: int) -> int:
    """Pair ``q``'s path, start first, into ``buf[q]``; returns its node count (0: no path)."""
    if start == goal:
        buf[q, 0] = start
        return 1
    if not joined:
        return 0
    k = trace_to(parent, start, goal, out)
    for i in range(k):
        buf[q, i] = out[i]
    return max(k, 0)


class RRTStarBase:
    """The planner around an RRT* query kernel: checks, tracing, scoring and batches.

    A subclass calls :meth:`_setup` and provides :meth:`_query` (one pair, filling
    ``self._parent``) and :meth:`_batch` (many pairs in one parallel call).
    """

    name = "rrtstar"
    label = "RRT*"

    def _setup(self, graph: WaypointGraph, costmap: CostMap, seed: int) -> None:
        self.graph, self.costmap = graph, costmap
        self.seed = int(seed)
        self._base = int(np.random.default_rng(self.seed).integers(0, 2**63 - 1))
        self._indptr: IntArray = np.ascontiguousarray(graph.indptr, np.int64)
        self._indices: IntArray = np.ascontiguousarray(graph.indices, np.int64)
        self._cost: FloatArray = np.ascontiguousarray(costmap.values, np.float64)
        self._parent: IntArray = np.empty(graph.n_nodes, np.int64)
        self.last_iterations = 0

    def pair_key(self, start: int, goal: int) -> int:
        """The random stream's initial state for a pair (as a Python int)."""
        return int(pair_key(np.uint64(self._base), int(start), int(goal), self.graph.n_nodes))

    def _query(self, start: int, goal: int, key: np.uint64) -> int:
        """Grow the tree for one pair into ``self._parent``; iterations used, or -1 (no path)."""
        raise NotImplementedError

    def _batch(self, starts: IntArray, goals: IntArray, lens: IntArray, buf: Int32Array) -> None:
        """Pair ``q``'s path into ``buf[q, :lens[q]]`` (``lens[q] = 0``: no path), in parallel."""
        raise NotImplementedError

    def plan_nodes(self, start: int, goal: int) -> IntArray:
        """Node path only (raises :class:`~spikenav.core.errors.NoPathError`)."""
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        if start == goal:
            return np.array([start], np.int64)
        it = self._query(start, goal, np.uint64(self.pair_key(start, goal)))
        if it < 0:
            raise no_path(self.graph, start, goal)
        self.last_iterations = it
        out = np.empty(self.graph.n_nodes, np.int64)
        return out[: trace_to(self._parent, start, goal, out)].copy()

    def plan(self, start: int, goal: int) -> PlanResult:
        nodes = self.plan_nodes(start, goal)
        return make_result(
            self.graph, self.costmap, nodes, self.name, steps=self.last_iterations if len(nodes) > 1 else 0
        )

    def plan_many(self, starts: npt.ArrayLike, goals: npt.ArrayLike | None = None) -> PathBatch:
        """Paths for many pairs, in parallel numba calls (the same paths as :meth:`plan`)."""
        S, G = as_pairs(starts, goals)
        if not len(S):
            return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
        check_nodes(self.graph, S.min(), S.max(), G.min(), G.max())
        n = self.graph.n_nodes
        chunk = max(1, min(len(S), _BATCH_BUFFER_BYTES // (4 * max(n, 1))))
        buf: Int32Array = np.empty((chunk, n), np.int32)
        paths_flat, all_lens = [], []
        for a in range(0, len(S), chunk):
            s, g = S[a : a + chunk], G[a : a + chunk]
            lens = np.zeros(len(s), np.int64)
            self._batch(s, g, lens, buf)
            mask = np.arange(n)[None, :] < lens[:, None]
            paths_flat.append(buf[: len(s)][mask].astype(np.int64))
            all_lens.append(lens)
        offsets = np.concatenate([[0], np.cumsum(np.concatenate(all_lens))]).astype(np.int64)
        return PathBatch(np.concatenate(paths_flat), offsets)
