"""Event-driven SWP engine (numba): the wavefront's first-spike times, event by event.

A neuron at rest fires on its first input, so the first-spike time of every neuron is the
least total delay from the start (see :mod:`spikenav.swp.dynamics` for the literal
time-stepped equations this must agree with). The engine therefore never steps through idle
time: it keeps a bucket queue (Dial's algorithm) indexed by arrival time modulo
``max_delay + 1``, which is exact for integer delays, and touches each synapse at most once.

While the wave spreads it also records, for the causal readout, the *cause* of each spike: of
the neighbours ``j`` with ``t_j + D_ji = t_i``, the one whose own least-delay route from the
start is shortest in metres, then the lowest id. Tracing causes back from the goal gives the
least-delay path, and among those the shortest.

Modes
-----
* :func:`query` - stop when the goal fires (the whole goal time step is completed, so every
  neuron firing together with the goal is in the table, as in the time-stepped model);
* :func:`full_wave` - run until no spike is in flight: every first-spike time from one source;
* :func:`batch_waves` - full waves from many sources, in parallel over sources.

Spikes re-emitted by neurons that fire again (see :mod:`~spikenav.swp.dynamics`) never change
a first-spike time, so the engine does not simulate them.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: Two route lengths closer than this (metres) count as equal when choosing a spike's cause,
#: so that float rounding of equal sums cannot decide between equally long routes.
LENGTH_TOL_M = 1e-9

_NO_TIME = -1


@njit(cache=True, nogil=True)
def _wave(indptr, indices, delays, elen, source, goal, max_delay, t_first, parent, length, tent, pool_node, pool_next, heads):
    """Core bucket-queue wave. ``goal < 0`` runs a full wave. Returns (goal_time, spikes, last_time).

    Work arrays (``t_first``, ``parent``, ``length``, ``tent``, ``pool_*``, ``heads``) are
    overwritten; they are passed in so repeated queries allocate nothing.
    """
    n = t_first.shape[0]
    nb = max_delay + 1
    for i in range(n):
        t_first[i] = -1
        parent[i] = -1
        tent[i] = -1
        length[i] = 0.0
    for b in range(nb):
        heads[b] = -1
    n_pool = 0
    tent[source] = 0
    pool_node[0] = source
    pool_next[0] = -1
    heads[0] = 0
    n_pool = 1
    pending = 1  # entries in the queue (including stale ones)
    t = 0
    spikes = 0
    goal_time = -1
    while pending > 0:
        b = t % nb
        e = heads[b]
        heads[b] = -1
        while e >= 0:
            pending -= 1
            i = pool_node[e]
            e = pool_next[e]
            if t_first[i] >= 0 or tent[i] != t:
                continue  # stale entry: fired already or improved later
            t_first[i] = t
            spikes += 1
            if i == goal:
                goal_time = t
            if goal_time >= 0:
                continue  # finish the goal's time step without spreading further
            li = length[i]
            for k in range(indptr[i], indptr[i + 1]):
                j = indices[k]
                if t_first[j] >= 0:
                    continue
                tj = t + delays[k]
                lj = li + elen[k]
                tt = tent[j]
                if tt < 0 or tj < tt:
                    tent[j] = tj
                    parent[j] = i
                    length[j] = lj
                    bj = tj % nb
                    pool_node[n_pool] = j
                    pool_next[n_pool] = heads[bj]
                    heads[bj] = n_pool
                    n_pool += 1
                    pending += 1
                elif tj == tt:
                    d = lj - length[j]
                    if d < -LENGTH_TOL_M or (d <= LENGTH_TOL_M and i < parent[j]):
                        parent[j] = i
                        length[j] = lj
        if goal_time >= 0:
            break
        t += 1
    return goal_time, spikes, t


def _pool_size(n_nodes: int, n_edges: int) -> int:
    # Each push follows a strict improvement of a tentative time along one edge: <= n_edges + 1.
    return n_edges + 1


class Workspace:
    """Preallocated work arrays for repeated queries on graphs of up to ``n`` nodes / ``m`` edges."""

    __slots__ = ("t_first", "parent", "length", "tent", "pool_node", "pool_next", "heads")

    def __init__(self, n: int, m: int, max_delay: int):
        self.t_first = np.empty(n, np.int64)
        self.parent = np.empty(n, np.int64)
        self.length = np.empty(n, np.float64)
        self.tent = np.empty(n, np.int64)
        size = _pool_size(n, m)
        self.pool_node = np.empty(size, np.int64)
        self.pool_next = np.empty(size, np.int64)
        self.heads = np.empty(max_delay + 1, np.int64)


def _check(indptr, indices, delays):
    if len(delays) != len(indices):
        raise ValueError(f"one delay per edge expected ({len(indices)}), got {len(delays)}")
    if len(delays) and int(np.min(delays)) < 1:
        raise ValueError("SWP delays are integers >= 1")


@njit(cache=True)
def _trace(parent, source, goal, out):
    """Follow causes from goal to source into ``out``; returns the path length in nodes."""
    k = 0
    i = goal
    while i != source:
        out[k] = i
        k += 1
        i = parent[i]
    out[k] = source
    k += 1
    # reverse in place: start first
    for a in range(k // 2):
        tmp = out[a]
        out[a] = out[k - 1 - a]
        out[k - 1 - a] = tmp
    return k


def query(indptr, indices, delays, elen, source: int, goal: int, workspace: Workspace | None = None):
    """Run a wave from ``source`` until ``goal`` fires.

    Returns
    -------
    goal_time : int
        The goal's first-spike time, or -1 if it can never fire.
    spikes : int
        Neurons that fired up to and including the goal's time step.
    ws : Workspace
        ``ws.t_first`` (first-spike times, -1 = not fired) and ``ws.parent`` (causes).
    """
    n = len(indptr) - 1
    max_delay = int(delays.max()) if len(delays) else 1
    ws = workspace
    if ws is None or len(ws.heads) <= max_delay or len(ws.t_first) != n or len(ws.pool_node) < len(indices) + 1:
        ws = Workspace(n, len(indices), max_delay)
    goal_time, spikes, _ = _wave(
        indptr, indices, delays, elen, int(source), int(goal), len(ws.heads) - 1,
        ws.t_first, ws.parent, ws.length, ws.tent, ws.pool_node, ws.pool_next, ws.heads,
    )
    return int(goal_time), int(spikes), ws


def full_wave(indptr, indices, delays, source: int, elen=None):
    """Every neuron's first-spike time for a wave started at ``source`` (-1: never fires).

    Returns ``(t_first, parent)``; ``parent`` holds the causal readout's causes.
    """
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    delays = np.ascontiguousarray(delays, dtype=np.int64)
    _check(indptr, indices, delays)
    if elen is None:
        elen = np.zeros(len(indices))
    n = len(indptr) - 1
    ws = Workspace(n, len(indices), int(delays.max()) if len(delays) else 1)
    _wave(indptr, indices, delays, np.ascontiguousarray(elen, np.float64), int(source), -1, len(ws.heads) - 1,
          ws.t_first, ws.parent, ws.length, ws.tent, ws.pool_node, ws.pool_next, ws.heads)
    return ws.t_first, ws.parent


@njit(cache=True, parallel=True)
def _batch(indptr, indices, delays, elen, sources, max_delay, out_t, out_parent):
    n = indptr.shape[0] - 1
    m = indices.shape[0]
    for s in prange(sources.shape[0]):
        t_first = np.empty(n, np.int64)
        parent = np.empty(n, np.int64)
        length = np.empty(n, np.float64)
        tent = np.empty(n, np.int64)
        pool_node = np.empty(m + 1, np.int64)
        pool_next = np.empty(m + 1, np.int64)
        heads = np.empty(max_delay + 1, np.int64)
        _wave(indptr, indices, delays, elen, sources[s], -1, max_delay, t_first, parent, length, tent, pool_node, pool_next, heads)
        out_t[s, :] = t_first
        out_parent[s, :] = parent


def batch_waves(indptr, indices, delays, sources, elen=None):
    """Full waves from each of ``sources`` (parallel over sources).

    Returns ``(t_first, parent)``, both ``(len(sources), n)``.
    """
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    delays = np.ascontiguousarray(delays, dtype=np.int64)
    _check(indptr, indices, delays)
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    n = len(indptr) - 1
    elen = np.zeros(len(indices)) if elen is None else np.ascontiguousarray(elen, np.float64)
    out_t = np.empty((len(sources), n), np.int64)
    out_parent = np.empty((len(sources), n), np.int64)
    _batch(indptr, indices, delays, elen, sources, int(delays.max()) if len(delays) else 1, out_t, out_parent)
    return out_t, out_parent
