"""One public SWP plan as one compiled call: staleness check, wave, causal trace and scores.

:meth:`spikenav.model.Model.plan` with the default SWP (causal readout, event engine) goes
through a :class:`FastPlan` built once per (layers, delay resolution) and cached on the model.
Everything that depends only on the model is prepared here once: the packed synapses and work
space of a :class:`~spikenav.swp.event.engine.PathQuery`, the cost map's delays and float values, edge
lengths, the cells of the nodes. A call then makes one compiled call that

1. runs the wave until the goal fires and traces the causal path (the engine's own kernels);
2. sums the path's delays, float costs and lengths, and counts the wave's first spikes.

Before it, the plan checks in O(1) that the model's layers are those it was built from, at the
same :attr:`~spikenav.core.layers.CostLayers.version` (every write to the layers gives a new one);
otherwise the model rebuilds the plan.

Synaptic events and re-fires are counted from the first-spike times when first read
(:class:`~spikenav.planners.base.PlanResult`), so a plan that does not read them does not pay.

The result is the same :class:`~spikenav.planners.base.PlanResult` as the planner's
(``SWPPlanner.plan``); the tests compare them field by field.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from numba import njit

from spikenav.core.layers import CostMap
from spikenav.planners.base import PlanResult
from spikenav.swp._model import PlannedModel, Where
from spikenav.swp._types import F64Array, I64Array, Int, IntArray
from spikenav.swp.event._kernels import event_plan
from spikenav.swp.event.engine import PathQuery

#: The fast path is for small maps, where per-call overheads are what a plan costs. From this
#: size on, Model.plan goes through the SWP planner, which picks its engine for the map (the
#: grid-native engine on large grid maps) and whose per-call overheads no longer matter.
FAST_PLAN_MAX_NODES = 4096


@njit(cache=True, nogil=True)
def _pairwise_block(a: F64Array, lo: Int, n: Int) -> float:
    """Numpy's pairwise summation of a block of ``n <= 128`` values (eight accumulators)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return float(res)  # (a float64 already: for the type checker, which reads ``a``'s items as Any)


@njit(cache=True, nogil=True)
def pairwise_sum(a: F64Array, lo: Int, n: Int) -> float:
    """Numpy's pairwise summation of ``a[lo:lo + n]`` (as ``np.sum`` does it), so that the fast
    path's sums equal :func:`spikenav.planners.base.make_result`'s to the last bit.

    numpy splits a range of over 128 values in two halves (the first a multiple of 8) and adds
    the halves' sums; this walks the same tree with an explicit stack (numba's cache and
    recursive functions do not mix).
    """
    if n <= 128:
        return _pairwise_block(a, lo, n)
    los = np.empty(64, np.int64)
    ns = np.empty(64, np.int64)
    state = np.zeros(64, np.int64)  # 0: not split yet, 1: left half pending, 2: right half pending
    left = np.empty(64, np.float64)
    top = 0
    los[0] = lo
    ns[0] = n
    while True:
        if ns[top] > 128:
            state[top] = 1
            n2 = ns[top] // 2
            n2 -= n2 % 8
            los[top + 1] = los[top]
            ns[top + 1] = n2
            state[top + 1] = 0
            top += 1
            continue
        v = _pairwise_block(a, los[top], ns[top])
        top -= 1
        while top >= 0 and state[top] == 2:  # a right half is done: add it to its left half
            v = left[top] + v
            top -= 1
        if top < 0:
            return v
        left[top] = v  # a left half is done: now the right half
        state[top] = 2
        n2 = ns[top] // 2
        n2 -= n2 % 8
        los[top + 1] = los[top] + n2
        ns[top + 1] = ns[top] - n2
        state[top + 1] = 0
        top += 1


# Written out, not shared: event_plan's parameters (in another order), passed on to it (compiled
# kernels take their arrays one by one, not as a record).
@njit(cache=True, nogil=True)
def _fast(
    source: Int,
    goal: Int,
    t_first: IntArray,
    indptr: IntArray,
    syn: IntArray,
    delays: IntArray | None,
    shift: Int,
    elen: F64Array,
    mask: Int,
    parent: IntArray,
    length: F64Array,
    pool: IntArray,
    link: IntArray,
    tail: IntArray,
    out: IntArray,
    ef: F64Array,
    res: F64Array,
    scratch: F64Array,
) -> Int:
    """Returns the path's node count (0: no path, -1: queue too small).

    ``ef`` is (m, 2) float: each edge's cost-map value and length (one cache line per edge).
    Each path edge is found in the wave's own synapse array (hot after the wave; rows are
    sorted by target, packed or not). ``res`` <- (delay cost, normalized cost, length m, goal
    time, first spikes).
    """
    k = event_plan(indptr, syn, delays, shift, elen, source, goal, mask, t_first, parent, length, pool, link, tail, out)
    if k <= 0:
        return k
    dmask = (1 << shift) - 1
    dsum: Int = 0
    for i in range(k - 1):
        u = out[i]
        v = out[i + 1]
        lo = indptr[u]
        hi = indptr[u + 1]
        while lo < hi:  # binary search for u -> v
            mid = (lo + hi) >> 1
            if delays is None:  # packed synapses: (target << shift) | delay, sorted by target
                tgt = np.int64(syn[mid] >> shift)
            else:
                tgt = np.int64(syn[mid])
            if tgt < v:
                lo = mid + 1
            else:
                hi = mid
        if delays is None:
            dsum += np.int64(syn[lo] & dmask)
        else:
            dsum += np.int64(delays[lo])
        scratch[0, i] = ef[lo, 0]
        scratch[1, i] = ef[lo, 1]
    csum = pairwise_sum(scratch[0], 0, k - 1)
    lsum = pairwise_sum(scratch[1], 0, k - 1)
    T = t_first[goal]
    spikes = 0
    for i in range(t_first.shape[0]):
        if 0 <= t_first[i] <= T:
            spikes += 1
    res[0] = dsum
    res[1] = csum
    res[2] = lsum
    res[3] = T
    res[4] = spikes
    return k


class FastPlan:
    """The prepared default SWP plan of a model for one cost map (see the module docstring).

    Parameters
    ----------
    model : Model
    costmap : CostMap
        ``model.costmap(layers, delay_resolution)``.
    """

    def __init__(self, model: PlannedModel, costmap: CostMap):
        g = model.graph
        self.model_layers = model.layers
        self.version = model.layers.version  # the plan is for these layers at this version only
        self.graph = g
        self.costmap = costmap
        dl = np.ascontiguousarray(costmap.delays, np.int64)
        self.pq = PathQuery(g.indptr, g.indices, dl, g.edge_length_m)
        self.cells = [(int(rc[0]), int(rc[1])) for rc in g.rowcol]
        self.index: dict[tuple[int, int] | int, int] = {c: i for i, c in enumerate(self.cells)}
        self.index.update((i, i) for i in range(len(self.cells)))  # node ids look up as themselves
        self._cell = self.cells.__getitem__
        self.n = g.n_nodes
        self._res = np.zeros(5)
        self._scratch = np.zeros((2, max(self.n, 1)))  # per-edge costs and lengths of a path
        ind = np.ascontiguousarray(g.indices, np.int64)
        self._ef = np.ascontiguousarray(
            np.stack([np.asarray(costmap.values, np.float64), np.asarray(g.edge_length_m, np.float64)], axis=1)
        )
        self.refire_csr = (self.pq.indptr, ind, dl)
        from spikenav.swp.dynamics import DEFAULT_BETA

        self.beta = DEFAULT_BETA
        self._bind()

    def _bind(self) -> None:
        ws = self.pq.workspace
        # t_first is not in here: each call writes the first-spike times into a new array, the result's
        self._rest: tuple[Any, ...] = (
            *self.pq._pre,
            ws.mask,
            *ws.arrays()[1:],
            ws.path,
            self._ef,
            self._res,
            self._scratch,
        )
        self._path = ws.path
        # Compile (or load) the kernel for these argument types with a trivial query, then call its
        # entry point directly: it skips numba's type dispatch, and every array here keeps its dtype
        # and layout until _bind runs again.
        from numba import typeof

        args = (0, 0, np.empty(self.n, np.int64), *self._rest)
        _fast(*args)
        # (a numba dispatcher's attribute: the numba stub types a kernel as its Python function)
        cres = _fast.overloads.get(tuple(typeof(a) for a in args))  # type: ignore[attr-defined]
        self._call: Callable[..., Int] = cres.entry_point if cres is not None else _fast

    def plan(self, model: PlannedModel, start: Where, goal: Where) -> PlanResult | Literal[False] | None:
        """The :class:`PlanResult` of ``start -> goal``; ``None``: not for the fast path (the general
        path then plans or reports the error); ``False``: the model changed, build a new plan.
        """
        layers = model.layers
        if layers is not self.model_layers or layers._stamp != self.version:
            return False
        s = self.index.get(start)  # (row, col) cells and node ids alike
        g = self.index.get(goal)
        if s is None or g is None or s == g or type(start) in _NOT_IDS or type(goal) in _NOT_IDS:
            return None  # (True == 1 and 5.0 == 5 as dict keys: the general path refuses them)
        first = _empty(self.n, _i64)
        k = self._call(s, g, first, *self._rest)
        if k < 1:
            return self._unusual(k, s, g, first)
        return self._result(s, first, k)

    def _unusual(self, k: Int, s: int, g: int, first: I64Array) -> PlanResult:
        while k == -1:  # the queue's block pool was too small: enlarge it and run again
            self.pq._grow()
            self._bind()
            k = self._call(s, g, first, *self._rest)
        if k == 0:
            from spikenav.core.errors import NoPathError

            raise NoPathError(f"no path from {self.cells[s]} to {self.cells[g]}")
        return self._result(s, first, k)

    def _result(self, s: int, first: I64Array, k: Int) -> PlanResult:
        nodes = self._path[:k].tolist()
        d, c, length, T, spikes = self._res.tolist()
        r = _new(PlanResult)
        # fields left out take their class defaults (edge_relaxations 0, _refires None); path and
        # synaptic_events are made on first read (PlanResult's properties)
        r.__dict__ = {
            "nodes": nodes,
            "_cells": self.cells,
            "delay_cost": int(d),
            "normalized_cost": c,
            "length_m": length,
            "planner": "swp",
            "spikes": int(spikes),
            "steps": int(T),
            "first_spike": first,
            "_refire_args": (*self.refire_csr, s, int(T), self.beta),
        }
        return r


_new = object.__new__
_NOT_IDS = frozenset((bool, float))
_empty = np.empty
_i64 = np.int64
