"""Neuromorphic cost per plan: SWP spikes and synaptic events next to A*'s edge relaxations.

For every ordered pair ``(start, goal)`` of distinct waypoints (optionally at a minimum grid
distance, as Table II uses 2), plan once with the SWP (event engine; counts defined in
:mod:`spikenav.swp.neurocost`) and once with ``astar`` (the paper's A*, counting edge
relaxations: out-edges of expanded nodes to nodes not yet closed), on the same cost map.
Pairs where the goal is unreachable are skipped (and counted).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from spikenav.core.errors import NoPathError


@dataclass
class NeuroCost:
    """Means over the planned pairs (see the module docstring)."""

    pairs: int
    unreachable: int
    layers: list
    min_grid_distance: int
    swp_spikes_mean: float
    swp_synaptic_events_mean: float
    swp_steps_mean: float
    astar_edge_relaxations_mean: float
    astar_expansions_mean: float
    neurons: int
    synapses: int

    def to_dict(self) -> dict:
        """Return the counts as a dict."""
        return asdict(self)


def ordered_pairs(graph, min_grid_distance: int = 1) -> np.ndarray:
    """``(k, 2)`` node pairs ``s != g`` with Chebyshev grid distance ``>= min_grid_distance``."""
    n = graph.n_nodes
    s, g = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    s, g = s.ravel(), g.ravel()
    rc = np.asarray(graph.rowcol)
    dist = np.abs(rc[s] - rc[g]).max(axis=1)
    keep = (s != g) & (dist >= max(int(min_grid_distance), 1))
    return np.column_stack([s[keep], g[keep]])


def survey(model, layers=None, min_grid_distance: int = 1, progress=None) -> NeuroCost:
    """Mean SWP spikes / synaptic events and A* edge relaxations over all ordered pairs.

    Parameters
    ----------
    model : spikenav.Model
    layers : str or sequence of str, optional
        Cost layers (default: the model's standard planning layers).
    min_grid_distance : int
        Only pairs at least this far apart (Chebyshev, in cells).
    progress : callable, optional
        Called as ``progress(1)`` after each source node.

    Returns
    -------
    NeuroCost
    """
    swp = model.planner("swp", layers)
    astar = model.planner("astar", layers)
    pairs = ordered_pairs(model.graph, min_grid_distance)
    spikes, events, steps, relax, expand = [], [], [], [], []
    unreachable = 0
    last_source = None
    for s, g in pairs:
        s, g = int(s), int(g)
        if progress is not None and last_source is not None and s != last_source:
            progress(1)
        last_source = s
        try:
            r = swp.plan(s, g)
        except NoPathError:
            unreachable += 1
            continue
        a = astar.plan(s, g)
        spikes.append(r.spikes)
        events.append(r.synaptic_events)
        steps.append(r.steps)
        relax.append(a.edge_relaxations)
        expand.append(a.steps)
    if progress is not None and last_source is not None:
        progress(1)

    def mean(xs):
        return float(np.mean(xs)) if xs else float("nan")

    return NeuroCost(
        pairs=len(spikes),
        unreachable=unreachable,
        layers=list(model.costmap(layers).layers),
        min_grid_distance=int(min_grid_distance),
        swp_spikes_mean=mean(spikes),
        swp_synaptic_events_mean=mean(events),
        swp_steps_mean=mean(steps),
        astar_edge_relaxations_mean=mean(relax),
        astar_expansions_mean=mean(expand),
        neurons=model.graph.n_nodes,
        synapses=model.graph.n_edges,
    )
