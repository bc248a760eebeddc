"""The planning problem, the result every planner returns, and the planner registry.

As in OMPL, the planner, the problem (graph, start, goal) and the objective (a
:class:`~spikenav.layers.CostMap`) are kept apart, so every planner is compared on the same
problem and scored with the same cost: ``normalized_cost`` is always the sum of the combined
float values of the path's edges, ``delay_cost`` the sum of its integer SWP delays and
``length_m`` the sum of its edge lengths, whatever planner produced the path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from ..errors import SpikenavError
from ..graph import WaypointGraph
from ..layers import CostMap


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
        Spikes emitted by the SWP up to the goal's first spike (0 for other planners); see
        :mod:`spikenav.swp.neurocost` (also :attr:`spikes_emitted`).
    synaptic_events : int
        Spikes delivered through synapses up to the goal's first spike (SWP only).
    edge_relaxations : int
        Edges relaxed by a search planner (A*: out-edges of expanded nodes to open nodes).
    steps : int
        SWP time steps until the goal fired (= the goal's first-spike time); node expansions
        for search planners.
    first_spike : int array or None
        SWP first-spike time of every neuron (-1 if it never fired); None for other planners.
    """

    nodes: list[int]
    path: list[tuple[int, int]]
    delay_cost: int
    normalized_cost: float
    length_m: float
    planner: str
    spikes: int = 0
    steps: int = 0
    first_spike: np.ndarray | None = field(default=None, repr=False)
    synaptic_events: int = 0
    edge_relaxations: int = 0

    @property
    def spikes_emitted(self) -> int:
        """Spikes emitted up to the goal's first spike (the same as :attr:`spikes`)."""
        return self.spikes

    def to_dict(self) -> dict:
        return {
            "planner": self.planner,
            "path": [list(p) for p in self.path],
            "delay_cost": int(self.delay_cost),
            "normalized_cost": float(self.normalized_cost),
            "length_m": float(self.length_m),
            "spikes": int(self.spikes),
            "steps": int(self.steps),
            "spikes_emitted": int(self.spikes),
            "synaptic_events": int(self.synaptic_events),
            "edge_relaxations": int(self.edge_relaxations),
        }


def make_result(graph: WaypointGraph, costmap: CostMap, nodes: Sequence[int], planner: str, **extra) -> PlanResult:
    """Score a node path on the shared objective."""
    nodes = [int(n) for n in nodes]
    edges = graph.path_edges(nodes) if len(nodes) > 1 else np.zeros(0, dtype=np.int64)
    return PlanResult(
        nodes=nodes,
        path=[graph.cell(n) for n in nodes],
        delay_cost=int(costmap.delays[edges].sum()),
        normalized_cost=float(costmap.values[edges].sum()),
        length_m=float(graph.edge_length_m[edges].sum()),
        planner=planner,
        **extra,
    )


class Planner(Protocol):
    """What every planner provides.

    A planner is built once per (graph, cost map), doing any precomputation there, and then
    answers queries between node ids. It raises :class:`~spikenav.errors.NoPathError` when the
    goal is unreachable.
    """

    name: str

    def __init__(self, graph: WaypointGraph, costmap: CostMap, **options) -> None: ...

    def plan(self, start: int, goal: int) -> PlanResult: ...


_REGISTRY: dict[str, Callable[..., Planner]] = {}


def register(name: str):
    """Class decorator: make a planner available as ``name``."""

    def deco(cls):
        _REGISTRY[name] = cls
        cls.name = name
        return cls

    return deco


def available() -> tuple[str, ...]:
    _load_builtin()
    return tuple(sorted(_REGISTRY))


def make_planner(name: str, graph: WaypointGraph, costmap: CostMap, **options) -> Planner:
    """Build the planner registered as ``name``."""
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

    from .. import planners as pkg

    for mod in pkgutil.iter_modules(pkg.__path__):
        if mod.name != "base":
            importlib.import_module(f"{pkg.__name__}.{mod.name}")
