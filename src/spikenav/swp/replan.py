"""Incremental replanning for the SWP on grid models: after a change, only neurons whose
first-spike time changes fire again (kernels in :mod:`spikenav.swp.replan_kernels`).

>>> rp = Replanner(gq, source)        # doctest: +SKIP  (one full wave from the robot's cell)
>>> rp.path(goal)                     # doctest: +SKIP
>>> rp.replan(cells, new_delays)      # doctest: +SKIP  (an obstacle: delay 0 removes a cell)
>>> rp.path(goal)                     # doctest: +SKIP  (= a fresh wave's path on the new delays)

What is guaranteed: after every :meth:`Replanner.replan`, the first-spike time of *every*
neuron (:meth:`Replanner.first_spike`) equals that of a fresh full wave from the source on the
new delays, and :meth:`Replanner.path` equals the causal path of a fresh wave to that goal
(``GridQuery(s, g)``: the same nodes). A point-to-point wave's own first-spike times are these
up to the goal's time (-1 after it). A repair costs work in proportion to the neurons that fire
again and their neighbours, never a pass over the whole map; :meth:`first_spike` (a new array
of every node's time) is the only call that reads the whole map.

Delays are per cell (the cost of entering it), as in maps imported from images; the
:class:`~spikenav.swp.grid_engine.GridQuery` shares them, so its later waves see the change.
Build the query for the replanner (``GridQuery.from_graph(graph, costmap.delays)``) rather
than taking a model's cached planner's, whose delays must keep matching the model's layers.
"""

from __future__ import annotations

import numpy as np

from ..errors import NoPathError, SpikenavError
from . import cell_kernels as C
from . import replan_kernels as K
from .grid_engine import GridQuery
from .grid_kernels import gtrace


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
    """

    def __init__(self, gq: GridQuery, source: int):
        L = gq.layout
        if len(L.dcell) == 0:
            raise ReplanError("incremental replanning needs per-cell delays (every in-edge of a cell the same)")
        if not 0 <= int(source) < gq.n:
            raise ReplanError("source out of range")
        self.gq = gq
        self.source = int(source)
        self._src = L.cell_of(self.source)
        gq.times(self.source)
        self.t = gq.t_first.copy()  # the repaired state: every cell's first-spike time (-1: none)
        nc = L.n_cells
        idt = gq.nxt.dtype
        self._nxt = np.empty(nc, idt)
        self._lost = np.empty(nc, idt)  # pages are touched only as far as a repair needs them
        self._skeys = np.empty(nc, np.int64)  # boundary times of the lost neurons
        self._sitems = np.empty(nc, idt)
        self._pdir = np.full(nc, C.NO_DIR, np.uint8)
        self._length = np.empty(nc if len(L.dlen) else 1, np.float64)
        self._head = np.empty(gq.mask + 1, np.int64)
        self._out = np.empty(max(gq.n, 1), np.int64)
        self.last_refired = 0

    def replan(self, nodes, delays) -> int:
        """Set the delay of entering each of ``nodes`` (0 removes the cell, as an obstacle) and
        repair the first-spike times; returns the number of neurons that fired again."""
        L = self.gq.layout
        nodes = np.atleast_1d(np.asarray(nodes, np.int64))
        delays = np.broadcast_to(np.asarray(delays, np.int64), nodes.shape)
        if len(nodes) and (nodes.min() < 0 or nodes.max() >= self.gq.n):
            raise ReplanError("node id out of range")
        top = np.iinfo(L.dcell.dtype).max
        if len(delays) and (delays.min() < 0 or delays.max() > top):
            raise ReplanError(f"delays must be in 0..{top} here (0 removes a cell)")
        cells = L.cells_of(nodes)
        if len(cells) > 1:
            _, last = np.unique(cells[::-1], return_index=True)  # the last change of a cell wins
            keep = np.sort(len(cells) - 1 - last)
            cells, delays = cells[keep], delays[keep]
        if np.any((cells == self._src) & (delays == 0)):
            raise ReplanError("the wave's source cannot be removed")
        if len(delays) and int(delays.max()) > L.max_delay:
            L.max_delay = int(delays.max())
            self.gq.delays_changed()
            if self.t.dtype != self.gq.t_first.dtype:  # times may now pass int32
                self.t = self.t.astype(self.gq.t_first.dtype)
        mask = self.gq.mask
        if len(self._head) != mask + 1:
            self._head = np.empty(mask + 1, np.int64)
        n = K.repair(L.dcell, L.deg, L.off, self.t, self._src, cells, np.ascontiguousarray(delays), mask, self._nxt,
                     self._lost, self._skeys, self._sitems)
        self.last_refired = int(n)
        return int(n)

    def first_spike(self) -> np.ndarray:
        """Every node's first-spike time (-1: never fires), a new array."""
        L = self.gq.layout
        out = np.empty(self.gq.n, np.int64)
        if L.full:
            C.full_times(self.t, L.shape[0], L.shape[1], out)
        else:
            out[:] = self.t[L.cells]
        return out

    def path(self, goal: int) -> np.ndarray:
        """The causal path from the source to ``goal`` on the current delays (the same as a fresh wave's)."""
        L = self.gq.layout
        if not 0 <= goal < self.gq.n:
            raise ReplanError("goal out of range")
        g = L.cell_of(goal)
        if self.t[g] < 0:
            raise NoPathError(f"no spike can reach neuron {goal} from neuron {self.source}")
        C.goal_causes(L.dcell, L.off, L.dlen, self.t, self._src, g, self.gq.mask, self._nxt, self._head, self._pdir,
                      self._length, self._lost)
        k = gtrace(self._pdir, L.off, self._src, g, self._out)
        return L.nodes_of(self._out[:k])
