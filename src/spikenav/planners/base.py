"""The planning problem, the result every planner returns, and the planner registry.

As in OMPL, the planner, the problem (graph, start, goal) and the objective (a
:class:`~spikenav.core.layers.CostMap`) are kept apart, so every planner is compared on the same
problem and scored with the same cost: ``normalized_cost`` is always the sum of the combined
float values of the path's edges, ``delay_cost`` the sum of its integer SWP delays and
``length_m`` the sum of its edge lengths, whatever planner produced the path.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np

from spikenav.core.arrays import IntArray
from spikenav.core.errors import SpikenavError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostMap


class PlannerError(SpikenavError, ValueError):
    """Unknown planner or invalid planner option."""


@dataclass
class PlanResult:
    """A planned path and its scores.

    Attributes
    ----------
    nodes : list of int
        Node ids, start first, goal last.
    path : list of (row, col)
    delay_cost : int
        Sum of the integer delays along the path.
    normalized_cost : float
        Sum of the combined (rescaled, float) costs along the path.
    length_m : float
    planner : str
    spikes : int
        First spikes of the SWP up to the goal's first spike: the neurons that fired in steps
        ``0..T`` (the fire-once wave a chip runs; 0 for other planners). The same on every
        backend (event engine, reference, Brian2, a NIR run); see :mod:`spikenav.swp.neurocost`
        (also :attr:`first_spikes`, :attr:`spikes_emitted`). Re-fires are not in it:
        :attr:`refires`.
    synaptic_events : int
        Spikes delivered through synapses up to the goal's first spike (SWP only; the
        fire-once wave's, :mod:`spikenav.swp.neurocost`). Given as None with the refire
        arguments, it is counted from ``first_spike`` when first read.
    edge_relaxations : int
        Edges relaxed by a search planner (A*: out-edges of expanded nodes to open nodes).
    steps : int
        SWP time steps until the goal fired (= the goal's first-spike time); node expansions
        for search planners.
    first_spike : int array or None
        SWP first-spike time of every neuron (-1 if it never fired); None for other planners.

    Examples
    --------
    Every planner returns one, scored on the same cost map:

    >>> from spikenav.core import CostLayers, WaypointGraph
    >>> from spikenav.planners import make_planner
    >>> g = WaypointGraph.grid(3, 3)
    >>> r = make_planner("dijkstra", g, CostLayers(g.n_edges).costmap()).plan(0, 8)
    >>> r.path, r.nodes
    ([(0, 0), (1, 1), (2, 2)], [0, 4, 8])
    >>> r.delay_cost, r.normalized_cost, round(r.length_m, 2)
    (2, 2.0, 14.14)
    >>> r.to_dict()["planner"]
    'dijkstra'
    """

    nodes: list[int]
    path: list[tuple[int, int]]
    delay_cost: int
    normalized_cost: float
    length_m: float
    planner: str
    spikes: int = 0
    steps: int = 0
    first_spike: IntArray | None = field(default=None, repr=False)
    synaptic_events: int = 0
    edge_relaxations: int = 0
    _refires: int | None = field(default=None, repr=False, compare=False)
    _refire_args: tuple[Any, ...] | None = field(default=None, repr=False, compare=False)

    @property
    def spikes_emitted(self) -> int:
        """Spikes emitted by the fire-once wave up to the goal's first spike (= :attr:`spikes`)."""
        return self.spikes

    @property
    def first_spikes(self) -> int:
        """Neurons that fired a first spike in steps ``0..T`` (= :attr:`spikes`)."""
        return self.spikes

    @property
    def refires(self) -> int:
        """Spikes of neurons firing *again* in steps ``0..T`` under the paper's dynamics
        (Eqs. 1-4, beta = -10: echoes re-fire a recovered neuron); 0 for other planners.

        Measured by the reference simulator while it steps the equations; the fire-once
        backends count them with :func:`spikenav.swp.dynamics.count_refires` (on first use).
        The same on every backend; re-fires change no first-spike time and no path.
        """
        if self._refires is None:
            if self._refire_args is None:
                return 0
            from spikenav.swp.dynamics import count_refires

            self._refires = count_refires(*self._refire_args)[1]
        return self._refires

    def to_dict(self, refires: bool | None = None) -> dict[str, Any]:
        """The result as JSON-ready values.

        ``refires``: count the echo re-fires (:attr:`refires`) for ``"refires"``; None (default)
        counts them on maps of at most :data:`~spikenav.core.limits.REFIRES_AUTO_MAX_NODES` neurons
        (or when already counted) and gives None beyond, where counting takes far longer than
        the plan.
        """
        if refires is None:
            from spikenav.core import limits

            refires = (
                self._refires is not None
                or self._refire_args is None
                or len(self._refire_args[0]) - 1 <= limits.REFIRES_AUTO_MAX_NODES
            )
        return {
            "planner": self.planner,
            "path": [list(p) for p in self.path],
            "delay_cost": int(self.delay_cost),
            "normalized_cost": float(self.normalized_cost),
            "length_m": float(self.length_m),
            "spikes": int(self.spikes),
            "steps": int(self.steps),
            "spikes_emitted": int(self.spikes),
            "first_spikes": int(self.spikes),
            "refires": int(self.refires) if refires else None,
            "synaptic_events": int(self.synaptic_events),
            "edge_relaxations": int(self.edge_relaxations),
        }


def _get_events(self: PlanResult) -> int:
    v = self.__dict__.get("_events")
    if v is None:
        if self._refire_args is None or self.first_spike is None:
            return 0
        from spikenav.swp.neurocost import wavefront_counts

        indptr, _, delays = self._refire_args[:3]
        src = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
        v = self.__dict__["_events"] = wavefront_counts(src, delays, self.first_spike, self._refire_args[4])[1]
    events: int = v
    return events


def _set_events(self: PlanResult, value: int) -> None:
    self.__dict__["_events"] = value


def _get_path(self: PlanResult) -> list[tuple[int, int]]:
    d = self.__dict__
    p = d.get("_path")
    if p is None:
        cells = d.get("_cells")
        p = d["_path"] = list(map(cells.__getitem__, self.nodes)) if cells is not None else []
    path: list[tuple[int, int]] = p
    return path


def _set_path(self: PlanResult, value: list[tuple[int, int]]) -> None:
    self.__dict__["_path"] = value


# synaptic_events and path stay dataclass fields (constructor, repr, eq) read through these
# properties, so that the fast default plan (swp.event.fastplan) can leave them to be made on first read.
# (mypy sees the fields' types; the properties keep them, so the two ignores hide no type change.)
PlanResult.synaptic_events = property(_get_events, _set_events, doc="Synaptic events (see the class docstring).")  # type: ignore[assignment]
PlanResult.path = property(_get_path, _set_path, doc="The path's (row, col) cells, start first.")  # type: ignore[assignment]


def make_result(
    graph: WaypointGraph, costmap: CostMap, nodes: Sequence[int] | IntArray, planner: str, **extra: Any
) -> PlanResult:
    """Score a node path on the shared objective.

    Parameters
    ----------
    graph : WaypointGraph
    costmap : CostMap
        The objective: ``normalized_cost`` sums its ``values``, ``delay_cost`` its ``delays``.
    nodes : sequence of int
        Node ids, start first; consecutive nodes must be joined by an edge.
    planner : str
        Name recorded in the result.
    **extra
        Further :class:`PlanResult` fields (``steps``, ``spikes``, ...).

    Returns
    -------
    PlanResult
        The path's cells, costs and length, recorded under ``planner`` with ``extra``.

    Raises
    ------
    GraphError
        If two consecutive nodes are not connected.

    Examples
    --------
    >>> from spikenav.core import CostLayers, WaypointGraph
    >>> from spikenav.planners import make_result
    >>> g = WaypointGraph.grid(1, 3)
    >>> r = make_result(g, CostLayers(g.n_edges).costmap(), [0, 1, 2], "by hand", steps=2)
    >>> r.path, r.delay_cost, r.length_m, r.steps
    ([(0, 0), (0, 1), (0, 2)], 2, 10.0, 2)
    """
    ids = [int(n) for n in nodes]
    edges = graph.path_edges(ids, costmap.values) if len(ids) > 1 else np.zeros(0, dtype=np.int64)
    if planner == "swp" and len(ids) > 1 and extra.get("first_spike") is not None and "_refires" not in extra:
        # an SWP wave: its re-fires (paper's beta) are counted from the same delays on first read
        from spikenav.swp.dynamics import DEFAULT_BETA

        extra.setdefault(
            "_refire_args",
            (graph.indptr, graph.indices, costmap.delays, ids[0], int(extra.get("steps", 0)), DEFAULT_BETA),
        )
    return PlanResult(
        nodes=ids,
        path=[graph.cell(n) for n in ids],
        delay_cost=int(costmap.delays[edges].sum()),
        normalized_cost=float(costmap.values[edges].sum()),
        length_m=float(graph.edge_length_m[edges].sum()),
        planner=planner,
        **extra,
    )


class Planner(Protocol):
    """What every planner provides.

    A planner is built once per (graph, cost map), doing any precomputation there, and then
    answers queries between node ids. It raises :class:`~spikenav.core.errors.NoPathError` when the
    goal is unreachable.

    Examples
    --------
    Every registered planner satisfies it:

    >>> from spikenav.core import CostLayers, WaypointGraph
    >>> from spikenav.planners import Planner, make_planner
    >>> g = WaypointGraph.grid(3, 3)
    >>> p: Planner = make_planner("astar_admissible", g, CostLayers(g.n_edges).costmap())
    >>> p.name, p.plan(0, 8).nodes
    ('astar_admissible', [0, 4, 8])
    """

    name: str

    def __init__(self, graph: WaypointGraph, costmap: CostMap, **options: Any) -> None: ...

    def plan(self, start: int, goal: int) -> PlanResult:
        """Return the least-cost plan ``start -> goal``."""
        ...


_REGISTRY: dict[str, Callable[..., Planner]] = {}


_P = TypeVar("_P", bound=Planner)


def register(name: str) -> Callable[[type[_P]], type[_P]]:
    """Class decorator: make a planner available as ``name`` (and set its ``name``).

    Parameters
    ----------
    name : str
        The name :func:`make_planner` and the command line know it by.

    Returns
    -------
    callable
        The decorator; it returns the class unchanged but for ``name``.

    Examples
    --------
    A planner that walks the first out-edge until it reaches the goal (skipped here: it would
    stay registered in this process):

    >>> from spikenav.planners import available, make_result, register
    >>> @register("first_edge")                          # doctest: +SKIP
    ... class FirstEdge:
    ...     def __init__(self, graph, costmap):
    ...         self.graph, self.costmap = graph, costmap
    ...     def plan(self, start, goal):
    ...         nodes = [start]
    ...         while nodes[-1] != goal:
    ...             nodes.append(int(self.graph.neighbours(nodes[-1])[0]))
    ...         return make_result(self.graph, self.costmap, nodes, self.name)
    >>> "first_edge" in available()                      # doctest: +SKIP
    True
    """

    def deco(cls: type[_P]) -> type[_P]:
        _REGISTRY[name] = cls
        cls.name = name
        return cls

    return deco


def available() -> tuple[str, ...]:
    """The names of every registered planner, sorted.

    Examples
    --------
    >>> from spikenav.planners import available
    >>> "swp" in available() and "dijkstra" in available()
    True
    """
    _load_builtin()
    return tuple(sorted(_REGISTRY))


def make_planner(name: str, graph: WaypointGraph, costmap: CostMap, **options: Any) -> Planner:
    """Build the planner registered as ``name``.

    Parameters
    ----------
    name : str
        One of :func:`available`.
    graph : WaypointGraph
    costmap : CostMap
        The objective every planner is scored on.
    **options
        The planner's own options (for example ``seed`` for ``rrtstar``).

    Returns
    -------
    Planner

    Raises
    ------
    PlannerError
        On an unknown name or an invalid option.

    Examples
    --------
    >>> from spikenav.core import CostLayers, WaypointGraph
    >>> from spikenav.planners import make_planner
    >>> g = WaypointGraph.grid(4, 4)
    >>> planner = make_planner("rrtstar", g, CostLayers(g.n_edges).costmap(), seed=1)
    >>> planner.plan(0, 15).nodes[-1]
    15
    >>> make_planner("nope", g, CostLayers(g.n_edges).costmap())
    Traceback (most recent call last):
    ...
    spikenav.planners.base.PlannerError: unknown planner 'nope'; choose from ...
    """
    _load_builtin()
    try:
        cls = _REGISTRY[name]
    except KeyError:
        raise PlannerError(f"unknown planner {name!r}; choose from {', '.join(sorted(_REGISTRY))}") from None
    return cls(graph, costmap, **options)


def _load_builtin() -> None:
    # Importing the modules registers them; done lazily to keep `import spikenav` light.
    import importlib
    import pkgutil

    package = __name__.rpartition(".")[0]  # this module's package, found without importing it
    for mod in pkgutil.iter_modules([str(Path(__file__).parent)]):
        if mod.name != "base":
            importlib.import_module(f"{package}.{mod.name}")
