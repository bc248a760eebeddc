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

Randomness: a splitmix64 stream per query, keyed by ``seed`` (through
:class:`numpy.random.Generator`) and the (start, goal) pair, so ``plan`` and ``plan_many`` give
the same path for a pair and the result does not depend on thread scheduling.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.planners._common import PathBatch, as_pairs, check_nodes, emit_path, no_path, trace_to
from spikenav.planners.base import PlannerError, make_result, register

_MASK = (1 << 64) - 1


@njit(cache=True, inline="always")
def _splitmix(state):
    state = (state + np.uint64(0x9E3779B97F4A7C15)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = state
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return state, z


@njit(cache=True)
def _rrt_query(indptr, indices, in_indptr, in_edges, edge_src, cost, xy, near_order, start, goal, key,
               max_iter, budget, goal_bias, in_tree, parent, gcost, stack):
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
        state, r = _splitmix(state)
        u01 = (r >> np.uint64(11)) * (1.0 / 9007199254740992.0)
        if u01 < goal_bias:
            smp = goal
        else:
            state, r = _splitmix(state)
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


@njit(cache=True)
def _pair_key(base, start, goal, n):
    s = np.uint64(base) ^ (np.uint64(start * n + goal) * np.uint64(0x9E3779B97F4A7C15))
    s, z = _splitmix(s)
    return z


@njit(cache=True, parallel=True)
def _rrt_many(indptr, indices, in_indptr, in_edges, edge_src, cost, xy, near_order, S, G, base, max_iter, budget,
              goal_bias, lens, flat, offsets, write):
    n = indptr.shape[0] - 1
    npairs = S.shape[0]
    nchunk = min(npairs, 256)
    for c in prange(nchunk):
        in_tree = np.empty(n, np.bool_)
        parent = np.empty(n, np.int64)
        gcost = np.empty(n)
        stack = np.empty(n + 1, np.int64)
        out = np.empty(n, np.int64)
        for q in range(c, npairs, nchunk):
            s = S[q]
            t = G[q]
            if s == t:
                k = 1
                out[0] = s
            else:
                key = _pair_key(base, s, t, n)
                it = _rrt_query(indptr, indices, in_indptr, in_edges, edge_src, cost, xy, near_order, s, t, key,
                                max_iter, budget, goal_bias, in_tree, parent, gcost, stack)
                k = 0 if it < 0 else trace_to(parent, s, t, out)
                if k < 0:
                    k = 0
            emit_path(flat, offsets, lens, q, out, k, write)


@register("rrtstar")
class RRTStarPlanner:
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

    def __init__(self, graph, costmap, seed: int = 0, max_iter: int | None = None, budget: int = 100, goal_bias: float = 0.05):
        if not 0.0 <= goal_bias <= 1.0:
            raise PlannerError("goal_bias must be within [0, 1]")
        if budget < 0:
            raise PlannerError("budget must be >= 0")
        self.graph, self.costmap = graph, costmap
        self.seed = int(seed)
        self.max_iter = int(max_iter) if max_iter is not None else 50 * max(graph.n_nodes, 1)
        self.budget, self.goal_bias = int(budget), float(goal_bias)
        self._base = int(np.random.default_rng(self.seed).integers(0, 2**63 - 1))
        self._indptr = np.ascontiguousarray(graph.indptr, np.int64)
        self._indices = np.ascontiguousarray(graph.indices, np.int64)
        self._in_indptr = np.ascontiguousarray(graph.in_indptr, np.int64)
        self._in_edges = np.ascontiguousarray(graph.in_edges, np.int64)
        self._edge_src = np.ascontiguousarray(graph.edge_src, np.int64)
        self._cost = np.ascontiguousarray(costmap.values, np.float64)
        self._xy = np.ascontiguousarray(graph.xy, np.float64)
        d = np.linalg.norm(self._xy[:, None, :] - self._xy[None, :, :], axis=-1)
        self._near = np.ascontiguousarray(np.argsort(d, axis=1, kind="stable"), np.int64)
        n = graph.n_nodes
        self._work = (np.empty(n, np.bool_), np.empty(n, np.int64), np.empty(n), np.empty(n + 1, np.int64))
        self.last_iterations = 0

    def _args(self):
        return (self._indptr, self._indices, self._in_indptr, self._in_edges, self._edge_src, self._cost, self._xy, self._near)

    def plan_nodes(self, start: int, goal: int) -> np.ndarray:
        check_nodes(self.graph, start, goal)
        start, goal = int(start), int(goal)
        if start == goal:
            return np.array([start], np.int64)
        in_tree, parent, gcost, stack = self._work
        key = np.uint64(_pair_key(np.uint64(self._base), start, goal, self.graph.n_nodes))
        it = _rrt_query(*self._args(), start, goal, key, self.max_iter, self.budget, self.goal_bias, in_tree, parent, gcost, stack)
        if it < 0:
            raise no_path(self.graph, start, goal)
        self.last_iterations = it
        out = np.empty(self.graph.n_nodes, np.int64)
        return out[: trace_to(parent, start, goal, out)].copy()

    def plan(self, start: int, goal: int):
        nodes = self.plan_nodes(start, goal)
        return make_result(self.graph, self.costmap, nodes, self.name, steps=self.last_iterations if len(nodes) > 1 else 0)

    def plan_many(self, starts, goals=None) -> PathBatch:
        """Paths for many pairs in one parallel numba call (same paths as :meth:`plan`)."""
        S, G = as_pairs(starts, goals)
        if not len(S):
            return PathBatch(np.zeros(0, np.int64), np.zeros(1, np.int64))
        check_nodes(self.graph, S.min(), S.max(), G.min(), G.max())
        args = (*self._args(), S, G, np.uint64(self._base), self.max_iter, self.budget, self.goal_bias)
        lens = np.zeros(len(S), np.int64)
        dummy = np.zeros(1, np.int64)
        _rrt_many(*args, lens, dummy, dummy, False)
        offsets = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
        flat = np.empty(int(offsets[-1]), np.int64)
        _rrt_many(*args, dummy, flat, offsets, True)
        return PathBatch(flat, offsets)
