"""The SWP engine's bucket queue: constants, sizes and the preallocated :class:`Workspace`.

Arrival times are integers, so the wave keeps a bucket queue (Dial's algorithm) indexed by
arrival time modulo a power of two above the largest delay. Waiting neurons are stored in
blocks of :data:`_BLOCK` entries (see :func:`spikenav.swp.wave_kernels._wave`).
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: Two route lengths closer than this (metres) count as equal when choosing a spike's cause,
#: so that float rounding of equal sums cannot decide between equally long routes.
LENGTH_TOL_M = 1e-9

_NO_TIME = -1


@intrinsic
def _prefetch(typingctx, arr, idx):
    """Hint the CPU to fetch ``arr[idx]`` into cache (LLVM ``prefetch``; no effect on results)."""
    sig = types.void(arr, idx)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]])
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])  # read, high locality, data
        return context.get_dummy_value()

    return sig, codegen


#: The bucket queue stores waiting neurons in blocks of this many entries (a power of two).
_BLOCK_LOG = 6
_BLOCK = 1 << _BLOCK_LOG
_BLOCK_MASK = _BLOCK - 1
#: Tentative time of a neuron no spike is on its way to (larger than any arrival time).
_UNREACHED = 1 << 62


def _bucket_mask(max_delay: int) -> int:
    """``nb - 1`` for the ``nb`` buckets of a wave: the least power of two above ``max_delay``."""
    return (1 << max(int(max_delay), 1).bit_length()) - 1


def _queue_blocks(n: int, mask: int) -> int:
    """Blocks that always suffice while no neuron's arrival time improves after it is queued
    (each neuron waits in at most one bucket, each bucket has one partly filled block).
    """
    return n // _BLOCK + min(mask + 1, max(n, 1)) + 2


class Workspace:
    """Preallocated work arrays for repeated queries on graphs of up to ``n`` nodes / ``m`` edges.

    ``t_first`` (first-spike times, -1 = not fired), ``parent`` (causes) and ``length``
    (metres of each neuron's causal route) hold the last wave's results. The bucket queue
    needs ``O(n + max_delay)`` memory (more only if arrival times improve after queuing, when
    it grows as needed); ``m`` is accepted for compatibility and not needed.
    """

    __slots__ = ("t_first", "parent", "length", "pool", "link", "tail", "path", "_max_delay")

    def __init__(self, n: int, m: int, max_delay: int):
        self._max_delay = max(int(max_delay), 1)
        mask = _bucket_mask(self._max_delay)
        self.t_first = np.empty(n, np.int64)
        self.parent = np.empty(n, np.int64)
        self.length = np.empty(n, np.float64)
        self.tail = np.empty(mask + 1, np.int64)
        self._alloc_queue(_queue_blocks(n, mask), np.int32 if n < 2**31 - 1 else np.int64)
        self.path = np.empty(max(n, 1), np.int64)

    def _alloc_queue(self, nblocks: int, dtype) -> None:
        self.pool = np.empty(nblocks << _BLOCK_LOG, dtype)
        self.link = np.empty(nblocks, np.int64)

    @property
    def max_delay(self) -> int:
        return self._max_delay

    @property
    def mask(self) -> int:
        """Bucket index mask (``buckets - 1``), :func:`_wave`'s argument before the arrays."""
        return len(self.tail) - 1

    def fits(self, n: int, max_delay: int) -> bool:
        return len(self.t_first) == n and self._max_delay >= max_delay

    def grow(self) -> None:
        """Double the queue's block pool (after a wave reported it too small)."""
        self._alloc_queue(2 * len(self.link), self.pool.dtype)

    def arrays(self) -> tuple:
        """The work arrays in :func:`_wave`'s argument order (after ``mask``)."""
        return (self.t_first, self.parent, self.length, self.pool, self.link, self.tail)
