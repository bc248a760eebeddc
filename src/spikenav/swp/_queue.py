"""The SWP's bucket queue (Dial's algorithm): its sizes, its inlined list operations, and prefetch.

Arrival times are integers, so a wave keeps one bucket per arrival time modulo a power of two
above the largest delay (:func:`bucket_mask`): a bucket then only ever holds one arrival time.
Two layouts:

* **blocks** (the event and grid waves, where a neuron's time may improve after it is queued):
  each bucket is a stack of contiguous blocks of :data:`BLOCK` neuron ids in ``pool``;
  ``tail[b]`` is one past the bucket's last entry (0: empty), ``link`` chains a bucket's blocks
  and the free blocks (:func:`queue_blocks` of them always suffice while no time improves). A
  neuron whose time improves is pushed again and its old entry is skipped when popped. The two
  block waves (:func:`spikenav.swp.event._kernels.event_wave`, :func:`spikenav.swp.grid._kernels.gwave`)
  write push and pop out in their loops: as inlined helpers taking the queue's arrays they cost
  reference counting on every push (measured 2.5-3x slower). They start the queue with
  :func:`block_queue_start` (once per wave).
* **lists** (waves in which each neuron is queued once per phase: per-cell delays, the
  goal-directed wave, repairs): an intrusive singly linked list per bucket, ``head[b]`` its first
  neuron and ``nxt[v]`` the next, pushed at the head (last in, first out): :func:`list_push`,
  :func:`list_take`, :func:`list_clear`, inlined (``@njit(inline="always")``) where they are used.

:func:`prefetch` hints the CPU to fetch what a neuron about to fire will read.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from spikenav.swp._types import Int, IntArray, NumArray

#: The block queue stores waiting neurons in blocks of this many entries (a power of two).
BLOCK_LOG = 6
BLOCK = 1 << BLOCK_LOG
BLOCK_MASK = BLOCK - 1
#: Tentative time of a neuron no spike is on its way to (larger than any arrival time).
UNREACHED = 1 << 62


def _prefetch(typingctx: Any, arr: Any, idx: Any) -> Any:
    """Hint the CPU to fetch ``arr[idx]`` into cache (LLVM ``prefetch``; no effect on results)."""
    sig = types.void(arr, idx)
    cg: Any = cgutils  # (numba's code generation has no types)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cg.get_item_pointer(context, builder, aryty, ary, [args[1]])
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cg.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])  # read, high locality, data
        return context.get_dummy_value()

    return sig, codegen


#: ``prefetch(arr, idx)`` in compiled code: :func:`_prefetch` as a numba intrinsic.
prefetch: Callable[[NumArray, Int], None] = intrinsic(_prefetch)


def bucket_mask(max_delay: int) -> int:
    """``nb - 1`` for the ``nb`` buckets of a wave: the least power of two above ``max_delay``."""
    return (1 << max(int(max_delay), 1).bit_length()) - 1


@njit(cache=True)
def queue_blocks(n: int, mask: int) -> int:
    """Blocks that always suffice while no neuron's arrival time improves after it is queued
    (each neuron waits in at most one bucket, each bucket has one partly filled block); compiled,
    so that kernels size their own queues with it too.
    """
    return n // BLOCK + min(mask + 1, max(n, 1)) + 2


@njit(cache=True, inline="always")
def block_queue_start(pool: IntArray, link: IntArray, tail: IntArray, source: Int) -> tuple[Int, Int, Int]:
    """Empty every bucket of the block queue, then queue ``source`` alone in bucket 0 (block 0).

    Returns the queue's scalars, which a wave keeps in its own variables: ``(nused, free_head,
    pending)``, the blocks ever handed out, the first free block (-1: none) and the entries waiting.
    """
    for b in range(tail.shape[0]):
        tail[b] = 0
    link[0] = -1
    pool[0] = source
    tail[0] = 1
    return 1, -1, 1


# -------------------------------------------------------------------------------- list queue
@njit(cache=True, inline="always")
def list_push(head: IntArray, nxt: IntArray, b: Int, v: Int) -> None:
    """Queue neuron ``v`` at the head of bucket ``b``'s list."""
    nxt[np.uint64(v)] = head[b]  # (unsigned: cells are never negative, no wraparound check)
    head[b] = v


@njit(cache=True, inline="always")
def list_take(head: IntArray, b: Int) -> Int:
    """Take bucket ``b``'s list off the queue: returns its first neuron (-1: empty)."""
    v: Int = head[b]
    head[b] = -1
    return v


@njit(cache=True, inline="always")
def list_clear(head: IntArray) -> None:
    """Empty every bucket's list."""
    for b in range(head.shape[0]):
        head[b] = -1
