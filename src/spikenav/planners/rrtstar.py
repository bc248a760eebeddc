"""RRT* (textbook) restricted to waypoint connections (numba).

A textbook RRT* (sample, nearest, steer, choose parent, rewire with subtree updates) on the
waypoint graph, following the paper's constraint that "for RRT*, the extension of the tree was
constrained to be only in the direction of waypoints". It is *not* the planner behind the
paper's RRT* rows: the authors' released RRT* behaves differently (it changes the new node, not
its parent, in "choose", and stops as soon as the goal joins) and is ``rrtstar_legacy``
(:mod:`spikenav.planners.rrtstar_legacy`). One iteration here:

1. **sample** a waypoint (the goal with probability ``goal_bias``, else uniformly); a sample
   already in the tree wastes the iteration;
2. **nearest**: the tree node closest to the sample in the plane (``graph.xy``);
3. **steer**: the out-neighbour of that node, not yet in the tree, whose direction is closest
   to the sample's (largest cosine; lower id on ties). None left: the iteration is wasted;
4. **choose parent**: among the new node's in-neighbours already in the tree, the one giving
   the least cost-from-start (float ``costmap.values``);
5. **rewire**: every tree out-neighbour whose cost-from-start drops by going through the new
   node is re-parented, and its subtree's costs are updated.

The search stops after ``max_iter`` iterations, or once the goal is in the tree and ``budget``
further iterations have been spent (default 100; ``budget=0`` stops as soon as the goal is
connected).

Randomness: the per-pair stream of :mod:`spikenav.planners._rrt_base`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.core.arrays import BoolArray, FloatArray, IntArray
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.planners._common import csr_both_ways
from spikenav.planners._rrt_base import Int32Array, RRTStarBase, pair_key, splitmix, store_path, uniform
from spikenav.planners.base import PlannerError, register


# Written out, not shared: the graph arrays (the CSR both ways and the costs) open every kernel taking them
# (_rrt_many, D* Lite's); numba takes the arrays one by one.
@njit(cache=True)
def _rrt_query(
    indptr: IntArray,
    indices: IntArray,
    in_indptr: IntArray,
    in_edges: IntArray,
    edge_src: IntArray,
    cost: FloatArray,
    xy: FloatArray,
    near_order: IntArray,
    start: int,
    goal: int,
    key: np.uint64,
    max_iter: int,
    budget: int,
    goal_bias: float,
    in_tree: BoolArray,
    parent: IntArray,
    gcost: FloatArray,
    stack: IntArray,
) -> int:
    """One RRT* query; fills ``parent``. Returns iterations used, or -1 if the goal never joined."""
    n = indptr.shape[0] - 1
    for i in range(n):
        in_tree[i] = False
        parent[i] = -1
        gcost[i] = np.inf
    in_tree[start] = True
    gcost[start] = 0.0
    state = np.uint64(key)
    goal_it = -1
    it = 0
    while it < max_iter:
        it += 1
        if goal_it >= 0 and it - goal_it > budget:
            break
        state, u01 = uniform(state)
        if u01 < goal_bias:
            smp = np.int64(goal)
        else:
            state, r = splitmix(state)
            smp = np.int64(r % np.uint64(n))
        if in_tree[smp]:
            continue
        near = -1
        for a in range(n):
            c = near_order[smp, a]
            if in_tree[c]:
                near = c
                break
        if near < 0:
            continue
        dx = xy[smp, 0] - xy[near, 0]
        dy = xy[smp, 1] - xy[near, 1]
        dn = np.sqrt(dx * dx + dy * dy)
        best = -1
        best_cos = -2.0
        for k in range(indptr[near], indptr[near + 1]):
            v = indices[k]
            if in_tree[v]:
                continue
            ex = xy[v, 0] - xy[near, 0]
            ey = xy[v, 1] - xy[near, 1]
            en = np.sqrt(ex * ex + ey * ey)
            cs = (ex * dx + ey * dy) / (en * dn) if en > 0 and dn > 0 else -1.0
            if cs > best_cos:
                best_cos = cs
                best = v
        if best < 0:
            continue
        v = best
        # choose parent among tree in-neighbours
        bp = -1
        bc = np.inf
        for a in range(in_indptr[v], in_indptr[v + 1]):
            e = in_edges[a]
            w = edge_src[e]
            if in_tree[w]:
                c = gcost[w] + cost[e]
                if c < bc:
                    bc = c
                    bp = w
        in_tree[v] = True
        parent[v] = bp
        gcost[v] = bc
        if v == goal and goal_it < 0:
            goal_it = it
        # rewire tree out-neighbours through v
        for k in range(indptr[v], indptr[v + 1]):
            w = indices[k]
            if not in_tree[w] or w == start:
                continue
            c = gcost[v] + cost[k]
            if c < gcost[w] - 1e-12:
                delta = c - gcost[w]
                parent[w] = v
                gcost[w] = c
                # shift the subtree of w (children of x are out-neighbours y with parent[y] == x)
                top = 0
                stack[top] = w
                top += 1
                while top > 0:
                    top -= 1
                    x = stack[top]
                    for kk in range(indptr[x], indptr[x + 1]):
                        y = indices[kk]
                        if in_tree[y] and parent[y] == x and y != w:
                            gcost[y] += delta
                            stack[top] = y
                            top += 1
    if not in_tree[goal]:
        return -1
    return it


# Written out, not shared: the parameters open as _rrt_query's, which it calls with them spelled out (as D* Lite's
# plan_pairs calls its search); numba takes the arrays one by one.
@njit(cache=True, parallel=True)
def _rrt_many(
    indptr: IntArray,
    indices: IntArray,
    in_indptr: IntArray,
    in_edges: IntArray,
    edge_src: IntArray,
    cost: FloatArray,
    xy: FloatArray,
    near_order: IntArray,
    S: IntArray,
    G: IntArray,
    base: np.uint64,
    max_iter: int,
    budget: int,
    goal_bias: float,
    lens: IntArray,
    buf: Int32Array,
) -> None:
    n = indptr.shape[0] - 1
    nchunk = min(S.shape[0], 256)
    # Written out, not shared: the batch loop of rrtstar_legacy's kernel too; the per-thread scratch and the
    # query kernel differ, and a compiled query passed in would compile the loop once per planner anyway.
    for c in prange(nchunk):
        in_tree = np.empty(n, np.bool_)
        parent = np.empty(n, np.int64)
        gcost = np.empty(n)
        stack = np.empty(n + 1, np.int64)
        out = np.empty(n, np.int64)
        for q in range(c, S.shape[0], nchunk):
            s, t = S[q], G[q]
            it = (
                0
                if s == t
                else _rrt_query(
                    indptr,
                    indices,
                    in_indptr,
                    in_edges,
                    edge_src,
                    cost,
                    xy,
                    near_order,
                    s,
                    t,
                    pair_key(base, s, t, n),
                    max_iter,
                    budget,
                    goal_bias,
                    in_tree,
                    parent,
                    gcost,
                    stack,
                )
            )
            lens[q] = store_path(parent, s, t, it >= 0, out, buf, q)


@register("rrtstar")
class RRTStarPlanner(RRTStarBase):
    """RRT* (textbook) on the waypoint graph (see the module docstring for the exact loop).

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        Float ``values`` are the costs used for choose-parent and rewiring.
    seed : int
        Seed of the :class:`numpy.random.Generator` that keys every query's random stream.
    max_iter : int, optional
        Iteration cap (default ``50 * n_nodes``).
    budget : int
        Iterations still spent after the goal joined the tree (default 100).
    goal_bias : float
        Probability of sampling the goal (default 0.05).
    """

    name = "rrtstar"
    label = "RRT* (textbook)"

    def __init__(
        self,
        graph: WaypointGraph,
        costmap: CostMap,
        seed: int = 0,
        max_iter: int | None = None,
        budget: int = 100,
        goal_bias: float = 0.05,
    ) -> None:
        if not 0.0 <= goal_bias <= 1.0:
            raise PlannerError("goal_bias must be within [0, 1]")
        if budget < 0:
            raise PlannerError("budget must be >= 0")
        self._setup(graph, costmap, seed)
        self.max_iter = int(max_iter) if max_iter is not None else 50 * max(graph.n_nodes, 1)
        self.budget, self.goal_bias = int(budget), float(goal_bias)
        self._csr = csr_both_ways(graph)
        self._xy: FloatArray = np.ascontiguousarray(graph.xy, np.float64)
        d = np.linalg.norm(self._xy[:, None, :] - self._xy[None, :, :], axis=-1)
        self._near: IntArray = np.ascontiguousarray(np.argsort(d, axis=1, kind="stable"), np.int64)
        n = graph.n_nodes
        self._in_tree: BoolArray = np.empty(n, np.bool_)
        self._gcost: FloatArray = np.empty(n)
        self._stack: IntArray = np.empty(n + 1, np.int64)

    def _graph_args(self) -> tuple[IntArray, IntArray, IntArray, IntArray, IntArray, FloatArray, FloatArray, IntArray]:
        """The graph, costs and nearness order, in the order the kernels take them."""
        return (*self._csr, self._cost, self._xy, self._near)

    def _query(self, start: int, goal: int, key: np.uint64) -> int:
        return _rrt_query(
            *self._graph_args(),
            start,
            goal,
            key,
            self.max_iter,
            self.budget,
            self.goal_bias,
            self._in_tree,
            self._parent,
            self._gcost,
            self._stack,
        )

    def _batch(self, starts: IntArray, goals: IntArray, lens: IntArray, buf: Int32Array) -> None:
        _rrt_many(
            *self._graph_args(),
            starts,
            goals,
            np.uint64(self._base),
            self.max_iter,
            self.budget,
            self.goal_bias,
            lens,
            buf,
        )
