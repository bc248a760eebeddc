"""Path readouts: from the spike table back to a path.

``causal`` (default)
    From the goal, step to the neighbour whose spike caused this one (``t_j + D_ji = t_i``).
    When several neighbours qualify, prefer the one whose own least-delay route from the start
    is shortest in metres, then the lower id. The result is a least-delay path and, among
    those, the shortest. The event engine records these causes as the wave spreads;
    :func:`causal_parents` recomputes them from first-spike times alone (used with the
    reference dynamics and to cross-check the engine).

``legacy``
    The authors' released trace-back, kept to reproduce their Table II: **a reconstruction of
    the published behaviour**, not the authors' code; its tie rules were chosen so that the
    SWP row of Table II comes out as published (50.91 m / 19.36 on ``fixed_wgts.pkl``). From the goal's first
    spike, among connected neighbours that spiked earlier, take the one with the earliest spike
    time; ties go to the nearest on the grid (a cardinal step before a diagonal one), then to
    the one listed last in the spike table (the higher id within a time step); repeat until the
    start. It ignores the delays, so it can return a path whose delay cost exceeds the wave's
    time: that is the released behaviour, not ours.

Both readouts use each neuron's first spike (see :mod:`spikenav.swp.dynamics` on re-firing).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.swp._trace import LENGTH_TOL_M, follow_parents, reverse_prefix
from spikenav.swp._types import F64Array, I64Array, IntArray

READOUTS = ("causal", "legacy")


def causal_parents(
    indptr: IntArray, indices: IntArray, delays: IntArray, elen: F64Array, first_spike: IntArray, source: int
) -> tuple[I64Array, F64Array]:
    """Causes of every first spike, from first-spike times (reference implementation).

    Returns ``(parent, length)``; ``parent[source] = -1``, ``-1`` for neurons that did not fire.
    """
    n = len(indptr) - 1
    src = np.repeat(np.arange(n), np.diff(indptr))
    parent = np.full(n, -1, dtype=np.int64)
    length = np.full(n, np.inf)
    length[source] = 0.0
    fired = np.flatnonzero(first_spike >= 0)
    # Process in time order so each cause's own length is final before it is used.
    for i in fired[np.argsort(first_spike[fired], kind="stable")]:
        if i == source:
            continue
        edges = np.flatnonzero((indices == i) & (first_spike[src] >= 0))
        ok = edges[first_spike[src[edges]] + delays[edges] == first_spike[i]]
        best_j, best_len = -1, np.inf
        for e in ok[np.argsort(src[ok], kind="stable")]:
            j = src[e]
            cand = length[j] + elen[e]
            if cand < best_len - LENGTH_TOL_M:
                best_j, best_len = j, cand
        parent[i] = best_j
        length[i] = best_len
    return parent, length


def trace_parents(parent: IntArray, source: int, goal: int) -> I64Array:
    """Node path from ``source`` to ``goal`` following ``parent`` links."""
    out = np.empty(len(parent), dtype=np.int64)
    k = follow_parents(parent, int(source), int(goal), out)
    return out[:k].copy()


@njit(cache=True)
def legacy_trace(
    indptr: IntArray, indices: IntArray, rowcol: IntArray, first_spike: IntArray, source: int, goal: int, out: IntArray
) -> int:
    """Trace the authors' legacy readout back from ``goal`` into ``out``; the compiled loop of :func:`legacy_path`.

    Returns
    -------
    int
        The path's length ``k`` (``out[:k]`` is the path, start first), or -1 if some neuron on
        the way has no connected neighbour that fired earlier.
    """
    # In the released code the spike table lists neurons by time, then by id within a step, and
    # the search keeps the last of equally good candidates: hence ">=" on the id below.
    k = 0
    i = goal
    out[k] = i
    k += 1
    while i != source:
        ti = first_spike[i]
        best = -1
        best_t = 0
        best_d = 0
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            tj = first_spike[j]
            if tj < 0 or tj >= ti:
                continue
            dr = rowcol[j, 0] - rowcol[i, 0]
            dc = rowcol[j, 1] - rowcol[i, 1]
            d = dr * dr + dc * dc
            if best < 0 or tj < best_t or (tj == best_t and (d < best_d or (d == best_d and j > best))):
                best, best_t, best_d = j, tj, d
        if best < 0:
            return -1
        i = best
        out[k] = i
        k += 1
    reverse_prefix(out, k)
    return k


def legacy_path(
    indptr: npt.ArrayLike,
    indices: npt.ArrayLike,
    rowcol: npt.ArrayLike,
    first_spike: npt.ArrayLike,
    source: int,
    goal: int,
) -> I64Array:
    """The authors' trace-back, reconstructed (see the module docstring): earliest-firing
    connected neighbour; ties to the nearer grid neighbour (cardinal before diagonal), then the
    higher id (the one listed last in the spike table), chosen to reproduce Table II.
    """
    first_spike = np.asarray(first_spike, np.int64)
    out = np.empty(len(first_spike), dtype=np.int64)
    k = legacy_trace(
        np.asarray(indptr, np.int64),
        np.asarray(indices, np.int64),
        np.asarray(rowcol, np.int64),
        np.asarray(first_spike, np.int64),
        int(source),
        int(goal),
        out,
    )
    if k < 0:
        raise ValueError("spike table has no earlier-firing neighbour to trace back through")
    return out[:k].copy()
