"""The event engine's preallocated work arrays (:class:`Workspace`), reused across queries."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spikenav.swp._queue import BLOCK_LOG, bucket_mask, queue_blocks
from spikenav.swp._types import F64Array, I64Array, IntArray

__all__ = ["Workspace"]


class Workspace:
    """Preallocated work arrays for repeated queries on graphs of up to ``n`` nodes / ``m`` edges.

    ``t_first`` (first-spike times, -1 = not fired), ``parent`` (causes) and ``length``
    (metres of each neuron's causal route) hold the last wave's results. The bucket queue
    needs ``O(n + max_delay)`` memory (more only if arrival times improve after queuing, when
    it grows as needed); ``m`` is accepted for compatibility and not needed.

    Parameters
    ----------
    n : int
        Neurons of the largest graph it serves.
    m : int
        Synapses (not needed; kept for compatibility).
    max_delay : int
        Largest delay of the graphs it serves.

    Examples
    --------
    >>> import numpy as np
    >>> from spikenav.swp.event import Workspace, query
    >>> indptr, indices = np.array([0, 2, 3, 4, 4]), np.array([1, 2, 3, 3])
    >>> delays = np.array([2, 1, 1, 3])  # 0 -> 1 (2), 0 -> 2 (1), 1 -> 3 (1), 2 -> 3 (3)
    >>> ws = Workspace(4, 4, max_delay=3)
    >>> goal_time, spikes, ws = query(indptr, indices, delays, None, 0, 3, workspace=ws)
    >>> goal_time, int(ws.parent[3])
    (3, 1)
    """

    __slots__ = ("t_first", "parent", "length", "pool", "link", "tail", "path", "_max_delay")

    def __init__(self, n: int, m: int, max_delay: int) -> None:
        self._max_delay = max(int(max_delay), 1)
        mask = bucket_mask(self._max_delay)
        self.t_first = np.empty(n, np.int64)
        self.parent = np.empty(n, np.int64)
        self.length = np.empty(n, np.float64)
        self.tail = np.empty(mask + 1, np.int64)
        self._alloc_queue(queue_blocks(n, mask), np.int32 if n < 2**31 - 1 else np.int64)
        self.path = np.empty(max(n, 1), np.int64)

    def _alloc_queue(self, nblocks: int, dtype: npt.DTypeLike) -> None:
        self.pool = np.empty(nblocks << BLOCK_LOG, dtype)
        self.link = np.empty(nblocks, np.int64)

    @property
    def max_delay(self) -> int:
        """Largest delay the bucket queue is sized for."""
        return self._max_delay

    @property
    def mask(self) -> int:
        """Bucket index mask (``buckets - 1``), :func:`event_wave`'s argument before the arrays."""
        return len(self.tail) - 1

    def fits(self, n: int, max_delay: int) -> bool:
        """Whether this workspace serves a graph of ``n`` nodes with delays up to ``max_delay`` as is."""
        return len(self.t_first) == n and self._max_delay >= max_delay

    def grow(self) -> None:
        """Double the queue's block pool (after a wave reported it too small)."""
        self._alloc_queue(2 * len(self.link), self.pool.dtype)

    def arrays(self) -> tuple[I64Array, I64Array, F64Array, IntArray, IntArray, IntArray]:
        """The work arrays in :func:`event_wave`'s argument order (after ``mask``)."""
        return (self.t_first, self.parent, self.length, self.pool, self.link, self.tail)
