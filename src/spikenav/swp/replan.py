"""Incremental replanning for the SWP on grid models: after a change, only neurons whose
first-spike time changes fire again (kernels in :mod:`spikenav.swp.replan_kernels`).

>>> rp = Replanner(gq, source)        # doctest: +SKIP  (one full wave from the robot's cell)
>>> rp.path(goal)                     # doctest: +SKIP
>>> rp.replan(cells, new_delays)      # doctest: +SKIP  (an obstacle: delay 0 removes a cell)
>>> rp.path(goal)                     # doctest: +SKIP  (= a fresh wave's path on the new delays)

Delays are per cell (the cost of entering it), as in maps imported from images; the
:class:`~spikenav.swp.grid_engine.GridQuery` shares them, so its later waves see the change.
Build the query for the replanner (``GridQuery.from_graph(graph, costmap.delays)``) rather
than taking a model's cached planner's, whose delays must keep matching the model's layers.
"""

from __future__ import annotations

import numpy as np

from ..errors import NoPathError, SpikenavError
from . import replan_kernels as K
from .bucket_queue import _bucket_mask
from .grid_engine import GridQuery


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
        self.gq = gq
        self.source = int(source)
        self._src = int(L.cells[self.source])
        gq.times(self.source)
        self.t = gq.t_first.astype(np.int64)
        self._mark = np.zeros(L.n_cells, np.int32)
        self._nxt = np.empty(L.n_cells, np.int32 if L.n_cells < 2**31 - 1 else np.int64)
        self._prv = np.empty_like(self._nxt)
        self._inq = np.zeros(L.n_cells, np.uint8)
        self._seen = np.zeros(L.n_cells, np.int32)
        self._stamp = 1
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
        cells = L.cells[nodes]
        _, last = np.unique(cells[::-1], return_index=True)  # the last change of a cell wins
        keep = np.sort(len(cells) - 1 - last)
        cells, delays = cells[keep], delays[keep]
        if np.any((cells == self._src) & (delays == 0)):
            raise ReplanError("the wave's source cannot be removed")
        if self._stamp > 2**31 - 8:
            self._mark[:] = 0
            self._stamp = 1
        L.max_delay = max(L.max_delay, int(delays.max()) if len(delays) else 0)
        mask = _bucket_mask(L.max_delay)
        n = K.repair(L.dcell, L.off, self.t, self._src, cells, delays.astype(np.int64), self._mark, self._stamp, mask,
                     self._nxt, self._prv, self._inq, np.int64(1) << 62)
        self._stamp += 3
        self.gq.delays_changed()
        self.last_refired = int(n)
        return int(n)

    def first_spike(self) -> np.ndarray:
        """Every node's first-spike time (-1: never fires), a new array."""
        return self.t[self.gq.layout.cells].copy()

    def path(self, goal: int) -> np.ndarray:
        """The causal path from the source to ``goal`` on the current delays (the same as a fresh wave's)."""
        L = self.gq.layout
        if not 0 <= goal < self.gq.n:
            raise ReplanError("goal out of range")
        if self._stamp > 2**31 - 8:
            self._seen[:] = 0
        k = K.tree_path(L.dcell, L.off, L.dlen, self.t, self._src, int(L.cells[goal]), self._seen, self._stamp,
                        self._out)
        self._stamp += 2
        if k == 0:
            raise NoPathError(f"no spike can reach neuron {goal} from neuron {self.source}")
        return self.gq.node_of[self._out[:k]].astype(np.int64)
