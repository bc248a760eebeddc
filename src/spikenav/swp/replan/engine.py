"""Incremental replanning for the SWP on grid models: after a change, only neurons whose
first-spike time changes fire again (kernels in :mod:`spikenav.swp.replan._kernels`), or, with a
goal, only those that can matter for the goal (:mod:`spikenav.swp.replan._goal_kernels`).

>>> rp = Replanner(gq, source, goal=goal)  # doctest: +SKIP  (full waves from the robot and the goal)
>>> rp.path(goal)                     # doctest: +SKIP
>>> rp.replan(cells, new_delays)      # doctest: +SKIP  (an obstacle: delay 0 removes a cell)
>>> rp.path(goal)                     # doctest: +SKIP  (= a fresh wave's path on the new delays)

What is guaranteed, after every :meth:`Replanner.replan`:

* **without a goal**, the first-spike time of *every* neuron (:meth:`Replanner.first_spike`)
  equals that of a fresh full wave from the source on the new delays, and
  :meth:`Replanner.path` equals the causal path of a fresh wave to that goal (``GridQuery(s,
  g)``: the same nodes). A repair works on the neurons that fire again and their neighbours.
* **with a goal**, the repair is goal-directed (Lifelong Planning A*, with the exact delay to the
  goal from a second wave, fired from the goal, as heuristic): the goal's time and
  ``path(goal)`` are exactly a fresh wave's, and the neurons that cannot matter for the goal keep
  their pending work in a queue that persists across repairs (a patch that is lifted again
  cancels most of it). Nothing stale is ever returned: :meth:`~Replanner.first_spike` and the
  path to any other node first complete the queue (as long as a repair of every neuron: about
  1-2 full waves after a 10x10 patch on a 1000x1000 map), so they too equal a fresh wave's.

No call reads the whole map except :meth:`first_spike` (a new array of every node's time) and
the construction. Delays are per cell (the cost of entering it), as in maps imported from images;
the :class:`~spikenav.swp.grid.engine.GridQuery` shares them, so its later waves see the change.
Build the query for the replanner (``GridQuery.from_graph(graph, costmap.delays)``) rather than
taking a model's cached planner's, whose delays must keep matching the model's layers.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.swp._trace import follow_dirs
from spikenav.swp._types import F64Array, I64Array, IntArray
from spikenav.swp.grid import _cells as cell_kernels
from spikenav.swp.grid._kernels import NO_DIR
from spikenav.swp.grid.engine import GridQuery
from spikenav.swp.grid.layout import GridLayout
from spikenav.swp.replan import _changes as changes
from spikenav.swp.replan import _goal_kernels as lpa
from spikenav.swp.replan import _kernels as repair_kernels
from spikenav.swp.replan._goal_run import run as _goal_run

_NO_HD = np.zeros(0, np.uint8)  # prepare's hd without a goal
_NO_CELLS = np.zeros(0, np.int32)  # its node -> cell table on a full grid (arithmetic)

#: The goal-directed kernels' leading arguments (:meth:`Replanner._qargs`): times, delays, offsets,
#: the heuristic's times and delays, its mode, the goal cell, the queue (buckets, links, keys,
#: lowest bucket) and the source cell.
_QArgs = tuple[
    IntArray,
    IntArray,
    IntArray,
    IntArray,
    IntArray,
    int,
    int,
    I64Array,
    IntArray,
    IntArray,
    I64Array,
    I64Array,
    I64Array,
    int,
]


class ReplanError(SpikenavError, ValueError):
    """A change replanning cannot apply (per-direction delays, a delay out of range, the source removed)."""


class Replanner:
    """First-spike times from one source on a grid model, repaired after delay changes.

    Parameters
    ----------
    gq : GridQuery
        With per-cell delays (``gq.layout.dcell``); its delays are changed in place by :meth:`replan`.
    source : int
        Node id of the wave's start.
    goal : int, optional
        Node id of the goal: repairs are then goal-directed (Lifelong Planning A*, kernels in
        :mod:`spikenav.swp.replan._goal_kernels`): a second full wave, from the goal, gives the
        heuristic. Without it every repair keeps every neuron exact.

    Raises
    ------
    ReplanError
        If the query has no per-cell delays, or a change is out of range.

    Examples
    --------
    >>> import numpy as np
    >>> from spikenav.swp.grid import GridLayout, GridQuery
    >>> from spikenav.swp.replan import Replanner
    >>> gq = GridQuery(GridLayout.from_cell_costs(np.ones((3, 3), np.int64)))
    >>> rp = Replanner(gq, 0, goal=8)
    >>> rp.path(8).tolist()
    [0, 4, 8]
    >>> _ = rp.replan([4], [0])  # an obstacle in the middle: delay 0 removes the cell
    >>> rp.path(8).tolist()
    [0, 1, 5, 8]
    """

    def __init__(self, gq: GridQuery, source: int, goal: int | None = None):
        L = gq.layout
        if len(L.dcell) == 0:
            raise ReplanError("incremental replanning needs per-cell delays (every in-edge of a cell the same)")
        if not 0 <= int(source) < gq.n:
            raise ReplanError("source out of range")
        if goal is not None and not 0 <= int(goal) < gq.n:
            raise ReplanError("goal out of range")
        self.gq = gq
        self.source = int(source)
        self._src = L.cell_of(self.source)
        gq.times(self.source)
        self.t: IntArray = gq.t_first.copy()  # the repaired state: every cell's first-spike time (-1: none)
        nc = L.n_cells
        idt = gq.nxt.dtype
        self._nxt: IntArray = np.empty(nc, idt)
        self._lost: IntArray = np.empty(nc, idt)  # pages are touched only as far as a repair needs them
        self._skeys = np.empty(nc, np.int64)  # boundary times of the lost neurons
        self._sitems: IntArray = np.empty(nc, idt)
        self._pdir: IntArray = np.full(nc, NO_DIR, np.uint8)
        self._length: F64Array = np.empty(nc if len(L.dlen) else 1, np.float64)
        self._head = np.empty(gq.mask + 1, np.int64)
        self._out = np.empty(max(gq.n, 1), np.int64)
        self.last_refired = 0
        self.last_popped = 0  # goal-directed: neurons taken off the queue by the last call
        self._cbuf = self._dbuf = self._hcbuf = self._hdbuf = np.empty(0, np.int64)
        self._top = int(np.iinfo(L.dcell.dtype).max)  # largest delay the layout can hold
        self.goal: int | None = None
        self._gcell = -1
        if goal is not None:
            self._set_goal(goal)

    # ------------------------------------------------------------------ goal-directed state
    def _set_goal(self, goal: int) -> None:
        L = self.gq.layout
        self.goal = g = int(goal)
        self._gcell = L.cell_of(g)
        # the heuristic: a wave from the goal on delays hd that never exceed the current ones
        back = GridLayout(
            L.shape, L.off, L.dcell.copy(), np.zeros(0, np.uint8), np.zeros(0), L.max_delay, L._cells, L.deg.copy()
        )
        self._back = Replanner(GridQuery(back), g)
        nc = L.n_cells
        idt = self.gq.nxt.dtype
        # the queue, every page written now (untimed, as the waves): a repair meets no first-touch fault
        self._qkey = np.full(nc, -1, np.int64)
        self._qnxt: IntArray = np.full(nc, -1, idt)
        self._qprv: IntArray = np.full(nc, -1, idt)
        self._qk2 = np.full(nc, -1, np.int64)
        for a in (self._nxt, self._lost, self._length):  # (the path's readout buffers too)
            a.fill(0)
        span = int(self.t.max()) + int(self._back.t.max()) + 1  # keys t + h, mostly below it
        S = 1 << max(12, int(2 * span).bit_length())
        self._Q = np.full(2 * S + 2, -1, np.int64)  # buckets by key, overflow, far list, second level
        self._st = np.array([S], np.int64)  # lowest bucket that may be non-empty
        self._counts = np.zeros(2, np.int64)

    def _qargs(self, hmode: int, goal_cell: int) -> _QArgs:
        L, b = self.gq.layout, self._back
        return (
            self.t,
            L.dcell,
            L.off,
            b.t,
            b.gq.layout.dcell,
            hmode,
            goal_cell,
            self._Q,
            self._qnxt,
            self._qprv,
            self._qkey,
            self._qk2,
            self._st,
            self._src,
        )

    def _run(self, goal_cell: int, hmode: int, budget: int = 2**62) -> int:
        while (status := _goal_run(*self._qargs(hmode, goal_cell), self._counts, budget)) == lpa.GROW:
            new = np.empty(4 * ((len(self._Q) - 2) // 2) + 2, np.int64)
            lpa.regrow(self._Q, new, self._qnxt, self._qprv, self._qkey, self._qk2, self._st)
            self._Q = new
        return int(status)

    def _complete(self) -> None:
        """Settle every neuron: the work goal-directed repairs left queued is done (h = 0), or, once
        that took a thirty-second of the map's neurons, a full wave replaces the rest (a neuron
        popped costs about 8 times a neuron of a full wave: so the cost stays below about 1.25 full
        waves, and small leftovers cost little).
        """
        if self.goal is None:
            return
        self._counts[:] = 0
        if lpa.rekey_all(*self._qargs(0, self._gcell), self._lost):
            if self._run(-1, 0, max(self.gq.n // 32, 16)) == lpa.BUDGET:
                self.gq.times(self.source)
                np.copyto(self.t, self.gq.t_first)
                lpa.clear(self._Q, self._qnxt, self._qkey, self._st)
        self.last_popped = int(self._counts[0])

    def replan(self, nodes: npt.ArrayLike, delays: npt.ArrayLike) -> int:
        """Set the delay of entering each of ``nodes`` (0 removes the cell, as an obstacle) and
        repair the first-spike times; returns the number of neurons that fired again (with a goal:
        that fired at a new time, ``last_popped`` counts every neuron the repair took up).
        """
        L = self.gq.layout
        node_ids = np.ascontiguousarray(np.atleast_1d(np.asarray(nodes, np.int64)).reshape(-1))
        new_delays = np.ascontiguousarray(np.atleast_1d(np.asarray(delays, np.int64)).reshape(-1))
        if len(new_delays) != len(node_ids) and len(new_delays) != 1:
            raise ReplanError("delays: one value, or one per node")
        m = len(node_ids)
        if len(self._cbuf) < m:
            self._cbuf, self._dbuf = np.empty(m, np.int64), np.empty(m, np.int64)
            self._hcbuf, self._hdbuf = np.empty(m, np.int64), np.empty(m, np.int64)
        top = self._top
        hd = self._back.gq.layout.dcell if self.goal is not None else _NO_HD
        n_changed, nd, maxd, err = changes.prepare(
            node_ids,
            new_delays,
            self.gq.n,
            _NO_CELLS if L.full else L.cells,
            L.shape[1],
            top,
            self._src,
            hd,
            self._gcell,
            self._cbuf,
            self._dbuf,
            self._hcbuf,
            self._hdbuf,
        )
        if err:
            raise ReplanError(
                (
                    "node id out of range",
                    f"delays must be in 0..{top} here (0 removes a cell)",
                    "the wave's source cannot be removed",
                )[err - 1]
            )
        cells, cell_delays = self._cbuf[:n_changed], self._dbuf[:n_changed]
        if maxd > L.max_delay:
            L.max_delay = int(maxd)
            self.gq.delays_changed()
            if self.t.dtype != self.gq.t_first.dtype:  # times may now pass int32
                self.t = self.t.astype(self.gq.t_first.dtype)
        mask = self.gq.mask
        if len(self._head) != mask + 1:
            self._head = np.empty(mask + 1, np.int64)
        if self.goal is not None:
            return self._replan_goal(cells, cell_delays, int(nd))
        n = repair_kernels.repair(
            L.dcell,
            L.deg,
            L.off,
            self.t,
            self._src,
            cells,
            cell_delays,
            mask,
            self._nxt,
            self._lost,
            self._skeys,
            self._sitems,
        )
        self.last_refired = int(n)
        return int(n)

    def _replan_goal(self, cells: I64Array, delays: I64Array, nd: int) -> int:
        L = self.gq.layout
        nb = 0
        if nd:  # the heuristic's delays must stay at or below the current ones: repair its wave
            b = self._back
            nb = int(
                repair_kernels.repair(
                    b.gq.layout.dcell,
                    b.gq.layout.deg,
                    L.off,
                    b.t,
                    b._src,
                    self._hcbuf[:nd],
                    self._hdbuf[:nd],
                    b.gq.mask,
                    b._nxt,
                    b._lost,
                    b._skeys,
                    b._sitems,
                )
            )
        self._counts[:] = 0
        q = self._qargs(1, self._gcell)
        lpa.apply_changes(q[0], q[1], L.deg, *q[2:], cells, delays)
        if nb:
            lpa.rekey(*q, self._back._lost, min(nb, len(self._back._lost)))
        if L.dcell[self._gcell] > 0:  # (a removed goal never fires: nothing to settle)
            self._run(self._gcell, 1)
        self.last_popped = int(self._counts[0])
        self.last_refired = int(self._counts[1])
        return self.last_refired

    def first_spike(self) -> I64Array:
        """Every node's first-spike time (-1: never fires), a new array.

        With a goal, the work the goal-directed repairs left queued is done first (about as
        long as a repair that keeps every neuron exact).
        """
        self._complete()
        L = self.gq.layout
        out = np.empty(self.gq.n, np.int64)
        if L.full:
            cell_kernels.full_times(self.t, L.shape[0], L.shape[1], out)
        else:
            out[:] = self.t[L.cells]
        return out

    def path(self, goal: int) -> I64Array:
        """The causal path from the source to ``goal`` on the current delays (the same as a fresh wave's)."""
        L = self.gq.layout
        if not 0 <= goal < self.gq.n:
            raise ReplanError("goal out of range")
        g = L.cell_of(goal)
        if goal != self.goal:
            self._complete()
        if self.t[g] < 0:
            raise NoPathError(f"no spike can reach neuron {goal} from neuron {self.source}")
        cell_kernels.goal_causes(
            L.dcell,
            L.off,
            L.dlen,
            self.t,
            self._src,
            g,
            self.gq.mask,
            self._nxt,
            self._head,
            self._pdir,
            self._length,
            self._lost,
        )
        k = follow_dirs(self._pdir, L.off, self._src, g, self._out)
        return L.nodes_of(self._out[:k])
