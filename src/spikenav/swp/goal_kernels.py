"""Compiled kernel of the goal-directed spike wave: A* as a first-spike wave on a padded grid.

The wave runs on reduced delays ``D'(u, v) = D(u, v) - h(u) + h(v)`` where ``h`` is an
admissible, consistent heuristic to the goal in delay units. Every ``D' >= 0`` (consistency), so
the reduced network is an ordinary SWP whose first-spike times are ``T'(v) = T(v) + h(v) - h(s)``:
neurons fire in the order of ``T(v) + h(v)`` (A*'s ``f``), the goal fires at ``T(g) - h(s)``, and
its causal path is a shortest path on the original delays (exact, like A* with a consistent
heuristic).

``h`` is the octile distance on the padded grid with the least straight delay ``s`` and the least
diagonal delay ``dg`` of the map (``min(dg, 2 s)``): a shortest-path distance on a grid whose every
move costs at most what the map's moves cost, hence consistent. On metric costs (maps imported
from Nav2) that is the octile distance times the least cell cost.

Delays are per target cell and step kind: ``dstr[j]`` for a straight step into ``j``, ``ddia[j]``
for a diagonal one (0: no neuron). Waiting neurons are entries ``(cell, next)`` on per-bucket
lists; a neuron whose time improves is queued again (the stale entry is skipped when its bucket
comes). Entries are never reused within a wave, so the entry list is also the list of cells to
reset afterwards: a query costs what it touches, not the map's size.
"""

from __future__ import annotations

import numpy as np
from numba import njit

NO_DIR = 255

_DR = (-1, -1, -1, 0, 0, 1, 1, 1)
_DC = (-1, 0, 1, -1, 1, -1, 0, 1)


@njit(cache=True, inline="always")
def _octile(r, c, gr, gc, s, dg):
    dr = abs(r - gr)
    dc = abs(c - gc)
    if dr < dc:
        return s * (dc - dr) + dg * dr
    return s * (dr - dc) + dg * dc


@njit(cache=True, nogil=True)
def goal_wave(dstr, ddia, wp, source, goal, s, dg, mask, unreached, t_first, pdir, ent_cell, ent_next, head, ring):
    """Goal-directed wave from padded cell ``source`` until ``goal`` fires; causes in ``pdir``.

    ``t_first`` holds ``unreached`` everywhere on entry and again on return. Returns
    ``(goal_time, spikes, events, entries)``: the goal's time on the original delays (-1: not
    reached), the neurons fired in the reduced wave's steps ``0..T'`` (the goal's step), the
    synaptic deliveries arriving by then, and the entries used (-1: ``ent_cell`` was too small).
    """
    cap = ent_cell.shape[0]
    for b in range(mask + 1):
        head[b] = -1
        ring[b] = 0
    offs = (-wp - 1, -wp, -wp + 1, -1, 1, wp - 1, wp, wp + 1)
    gr = goal // wp
    gc = goal - gr * wp
    sr = source // wp
    h_source = _octile(sr, source - sr * wp, gr, gc, s, dg)
    t_first[source] = 0
    pdir[source] = NO_DIR
    ent_cell[0] = source
    ent_next[0] = -1
    head[0] = 0
    used = 1
    pending = 1
    t = 0
    spikes = 0
    events = 0
    goal_time = -1
    full = False
    while pending > 0 and not full:
        b = t & mask
        while head[b] >= 0:
            e = head[b]
            head[b] = ent_next[e]
            pending -= 1
            i = ent_cell[e]
            if t_first[i] != t:
                continue  # stale: the neuron fired earlier
            spikes += 1
            if i == goal:
                goal_time = t
            if goal_time >= 0:
                continue
            ri = i // wp
            ci = i - ri * wp
            hi = _octile(ri, ci, gr, gc, s, dg)
            for d in range(8):
                j = i + offs[d]
                dd = np.int64(ddia[j]) if _DR[d] != 0 and _DC[d] != 0 else np.int64(dstr[j])
                if dd == 0:
                    continue
                tj = t + dd - hi + _octile(ri + _DR[d], ci + _DC[d], gr, gc, s, dg)
                ring[tj & mask] += 1
                if tj >= t_first[j]:
                    continue
                if used == cap:
                    full = True
                    break
                t_first[j] = tj
                pdir[j] = d
                bj = tj & mask
                ent_cell[used] = j
                ent_next[used] = head[bj]
                head[bj] = used
                used += 1
                pending += 1
            if full:
                break
        events += ring[b]
        ring[b] = 0
        if goal_time >= 0:
            break
        t += 1
    for e in range(used):
        t_first[ent_cell[e]] = unreached
    if full:
        return -1, 0, 0, -1
    return (goal_time + h_source if goal_time >= 0 else -1), spikes, events, used
