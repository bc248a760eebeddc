"""Reading causes back: how a spike's cause is chosen among ties, and the trace from goal to start.

Every engine records one cause per neuron (a parent id, or on the padded grid the direction it
came from) and every readout follows them back from the goal; the trace runs goal to start, so
it is reversed in place.
"""

from __future__ import annotations

from numba import njit

from spikenav.swp._types import Int, IntArray

#: Two route lengths closer than this (metres) count as equal when choosing a spike's cause,
#: so that float rounding of equal sums cannot decide between equally long routes.
LENGTH_TOL_M = 1e-9


@njit(cache=True, inline="always")
def reverse_prefix(out: IntArray, k: Int) -> None:
    """Reverse ``out[:k]`` in place (trace-backs run goal to start)."""
    for a in range(k // 2):
        tmp = out[a]
        out[a] = out[k - 1 - a]
        out[k - 1 - a] = tmp


@njit(cache=True)
def follow_parents(parent: IntArray, source: Int, goal: Int, out: IntArray) -> int:
    """Follow causes (``parent`` ids) from goal to source into ``out``, start first; returns the count."""
    k = 0
    i = goal
    while i != source:
        out[k] = i
        k += 1
        i = parent[i]
    out[k] = source
    k += 1
    reverse_prefix(out, k)
    return k


@njit(cache=True)
def follow_dirs(pdir: IntArray, off: IntArray, source: Int, goal: Int, out: IntArray) -> int:
    """Follow causes stored as directions (cell ``i`` came from ``i - off[pdir[i]]``) from
    ``goal`` back to ``source`` into ``out``, start first; returns the count.
    """
    k = 0
    i = goal
    while i != source:
        out[k] = i
        k += 1
        i = i - off[pdir[i]]
    out[k] = source
    k += 1
    reverse_prefix(out, k)
    return k
