"""The SWP's one bucket queue (Dial's algorithm), inlined into every compiled wave.

Arrival times are integers, so a wave keeps one bucket per arrival time modulo a power of two
above the largest delay (:func:`bucket_mask`): a bucket then only ever holds one arrival time.
Two layouts, each written once here as ``@njit(inline="always")`` operations:

* **blocks** (the event and grid waves, where a neuron's time may improve after it is queued):
  each bucket is a stack of contiguous blocks of :data:`BLOCK` neuron ids in ``pool``;
  ``tail[b]`` is one past the bucket's last entry (0: empty), ``link`` chains a bucket's blocks
  and the free blocks. A neuron whose time improves is pushed again and its old entry is skipped
  when popped (its time no longer matches). Buckets pop last in, first out, block by block:
  :func:`block_start`, :func:`block_push`, :func:`block_take`, :func:`block_span`,
  :func:`block_free`.
* **lists** (waves in which each neuron is queued once per phase: per-cell delays, repairs): an
  intrusive singly linked list per bucket, ``head[b]`` its first neuron and ``nxt[v]`` the next,
  pushed at the head (last in, first out as well): :func:`list_push`, :func:`list_take`.

The inlined operations take and return the queue's scalars (free list, blocks used) so that
they stay in registers in the caller's loop. :func:`prefetch` hints the CPU to fetch what a
neuron about to fire will read.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]  # (llvmlite ships no types)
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


# ------------------------------------------------------------------------------- block queue
@njit(cache=True, inline="always")
def block_start(pool: IntArray, link: IntArray, tail: IntArray, source: Int) -> tuple[Int, Int]:
    """Empty every bucket and queue ``source`` in bucket 0. Returns ``(free_head, nused)``:
    no free block yet, one block handed out.
    """
    for b in range(tail.shape[0]):
        tail[b] = 0
    link[0] = -1
    pool[0] = source
    tail[0] = 1
    return -1, 1


@njit(cache=True, inline="always")
def block_push(pool: IntArray, link: IntArray, tail: IntArray, b: Int, j: Int, free_head: Int,
               nused: Int) -> tuple[Int, Int]:
    """Queue neuron ``j`` in bucket ``b``, taking a block (a freed one first) when the bucket is
    empty or its block full. Returns ``(free_head, nused)``; ``nused < 0``: the pool ran out.
    """
    p = tail[b]
    if (p & BLOCK_MASK) == 0:
        if free_head >= 0:
            blk = free_head
            free_head = link[blk]
        elif nused < link.shape[0]:
            blk = nused
            nused += 1
        else:
            return free_head, -1
        link[blk] = ((p - 1) >> BLOCK_LOG) if p > 0 else -1
        p = blk << BLOCK_LOG
    pool[p] = j
    tail[b] = p + 1
    return free_head, nused


@njit(cache=True, inline="always")
def block_take(tail: IntArray, b: Int) -> Int:
    """Take bucket ``b`` off the queue: returns its tail (0: empty) for :func:`block_span`.

    Delays are >= 1, so nothing is pushed into the bucket being popped.
    """
    p: Int = tail[b]
    tail[b] = 0
    return p


@njit(cache=True, inline="always")
def block_span(link: IntArray, p: Int) -> tuple[Int, Int, Int]:
    """The block of a taken bucket whose last entry is at ``p - 1``: returns ``(blk, first, rest)``,
    its entries ``pool[first:p]`` (pop them from ``p - 1`` down) and the tail of the bucket's
    remaining blocks (0: none).
    """
    blk = (p - 1) >> BLOCK_LOG
    prev = link[blk]
    return blk, blk << BLOCK_LOG, ((prev + 1) << BLOCK_LOG) if prev >= 0 else 0


@njit(cache=True, inline="always")
def block_free(link: IntArray, blk: Int, free_head: Int) -> Int:
    """Put popped block ``blk`` on the free list; returns the new ``free_head``."""
    link[blk] = free_head
    return blk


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


# ----------------------------------------------------------------------- doubly linked lists
# (the goal-directed repair: a queued neuron's key changes in place, so it must leave its list)
@njit(cache=True, inline="always")
def dlist_push(head: IntArray, nxt: IntArray, prv: IntArray, b: Int, v: Int) -> None:
    """Queue neuron ``v`` at the head of bucket ``b``'s doubly linked list."""
    h = head[b]
    nxt[v] = h
    prv[v] = -1
    if h >= 0:
        prv[h] = v
    head[b] = v


@njit(cache=True, inline="always")
def dlist_unlink(head: IntArray, nxt: IntArray, prv: IntArray, b: Int, v: Int) -> None:
    """Take neuron ``v`` off bucket ``b``'s doubly linked list."""
    p = prv[v]
    n = nxt[v]
    if p >= 0:
        nxt[p] = n
    else:
        head[b] = n
    if n >= 0:
        prv[n] = p


@njit(cache=True, inline="always")
def dlist_pop(head: IntArray, nxt: IntArray, prv: IntArray, b: Int) -> Int:
    """Take the first neuron off bucket ``b``'s doubly linked list (it must not be empty)."""
    u: int = head[b]
    n = nxt[u]
    head[b] = n
    if n >= 0:
        prv[n] = -1
    return u
