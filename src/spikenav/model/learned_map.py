"""A learned map: the waypoint graph plus its cost layers, and planning on it."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from spikenav.core.errors import QueryError, SpikenavError
from spikenav.core.graph import GraphError, WaypointGraph
from spikenav.core.layers import STANDARD_LAYERS, CostLayers, CostMap
from spikenav.formats.parts import ModelParts
from spikenav.learning.fillin import fill_unlearned as _fill_unlearned
from spikenav.planners.base import PlanResult, make_planner

if TYPE_CHECKING:  # the compiled plans load numba: imported when a model first plans
    from spikenav.swp.event.fastplan import FastPlan
    from spikenav.swp.grid.goal import GoalPlan, NoGoalPlan

Cell = tuple[int, int]


class Model:
    """Waypoint graph + named per-edge cost layers (the SWP's delays, before combination).

    Parameters
    ----------
    graph : WaypointGraph
    layers : CostLayers, optional
        One value per edge of ``graph`` in each layer; default the standard layers, all 1.
    meta : dict, optional
        JSON-serialisable provenance (source, trials, seed, ...), saved with the model.

    Raises
    ------
    GraphError
        If ``layers`` do not have one value per edge of ``graph``.

    Examples
    --------
    >>> from spikenav.core.graph import WaypointGraph
    >>> from spikenav.model import Model
    >>> model = Model(WaypointGraph.grid(3, 3))
    >>> model.layers["obstacle"] = [5.0] * model.graph.n_edges  # ignored below: only "current" is planned on
    >>> result = model.plan((0, 0), (2, 2), layers=["current"])
    >>> result.path[0], result.path[-1], len(result.path)
    ((0, 0), (2, 2), 3)
    """

    def __init__(self, graph: WaypointGraph, layers: CostLayers | None = None, meta: dict | None = None):
        if layers is None:
            layers = CostLayers(graph.n_edges, STANDARD_LAYERS)
        if layers.n_edges != graph.n_edges:
            raise GraphError(f"layers have {layers.n_edges} edges, the graph {graph.n_edges}")
        self.graph = graph
        self.layers = layers
        self.meta = dict(meta or {})
        #: (H, W) int8 occupancy of the map a grid model was imported from (-1 unknown), or None
        self.map_cells: np.ndarray | None = None
        self._costmaps: dict = {}
        self._planners: dict = {}
        self._fast: dict = {}  # (layers, delay_resolution) -> swp.event.fastplan.FastPlan (default SWP plan)
        self._fast_default: FastPlan | GoalPlan | NoGoalPlan | None = (
            None  # the same for layers=None, delay_resolution=1
        )

    def __repr__(self) -> str:
        return f"Model({self.graph!r}, layers={list(self.layers.names)})"

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write the model file (NPZ + JSON metadata, atomic; see :mod:`spikenav.formats.modelfile`)."""
        from spikenav.formats.modelfile import save

        return save(self, path)

    @classmethod
    def from_parts(cls, parts: ModelParts) -> Model:
        """The model of a reader's parts (:class:`~spikenav.formats.parts.ModelParts`)."""
        model = cls(parts.graph, parts.layers, meta=parts.meta)
        model.map_cells = parts.map_cells
        return model

    def copy(self) -> Model:
        """A copy with its own layers and metadata (the graph, which never changes, is shared)."""
        out = Model(self.graph, self.layers.copy(), meta=dict(self.meta))
        out.map_cells = self.map_cells
        return out

    def fill_unlearned(self) -> Model:
        """A copy with the never-learned delays filled in as the authors' ``fixwgts.py`` did
        (:func:`spikenav.learning.fillin.fill_unlearned`; the counts are in ``meta["fill_in"]``).
        """
        return _fill_unlearned(self)[0]

    # ------------------------------------------------------------------ planning
    def node(self, where: Cell | int) -> int:
        """Node id from ``(row, col)`` (or an id, passed through after a range check)."""
        if isinstance(where, (int, np.integer)) and not isinstance(where, bool):
            if not 0 <= int(where) < self.graph.n_nodes:
                raise GraphError(f"node id {where} out of range")
            return int(where)
        if isinstance(where, bool):  # as the graph says of anything that is not a (row, col)
            raise GraphError(f"a waypoint is given as (row, col), got {where!r}")
        return self.graph.node(where)

    def costmap(self, layers: Iterable[str] | str | None = None, delay_resolution: int = 1, _fp=None) -> CostMap:
        """The combined cost map for a query (cached until the layers change)."""
        chosen = self.layers.resolve(layers)
        fp = self.layers.version if _fp is None else _fp
        if not fp:  # an edit block is open: nothing is cached against values that may change
            return self._make_costmap(chosen, delay_resolution)
        key = (chosen, int(delay_resolution), fp)
        cm = self._costmaps.get(key)
        if cm is None:
            if len(self._costmaps) > 32:
                self._costmaps.clear()
                self._planners.clear()
            cm = self._costmaps[key] = self._make_costmap(chosen, delay_resolution)
        return cm

    @property
    def metric(self) -> bool:
        """Whether moves cost their length in metres times the cell cost (:mod:`spikenav.formats.nav2.metric`)."""
        from spikenav.formats.nav2.metric import is_metric

        return is_metric(self)

    def _make_costmap(self, chosen, delay_resolution) -> CostMap:
        if self.metric:
            from spikenav.formats.nav2.metric import metric_costmap

            return metric_costmap(self, chosen, delay_resolution)
        return self.layers.costmap(chosen, delay_resolution)

    def planner(self, planner: str = "swp", layers=None, delay_resolution: int = 1, **options):
        """A planner built on this model's cost map (cached like :meth:`costmap`)."""
        fp = self.layers.version
        cm = self.costmap(layers, delay_resolution, _fp=fp)
        if not fp:
            return make_planner(planner, self.graph, cm, **options)
        key = (planner, cm.layers, cm.delay_resolution, fp, tuple(sorted(options.items())))
        p = self._planners.get(key)
        if p is None:
            p = self._planners[key] = make_planner(planner, self.graph, cm, **options)
        return p

    # Its Raises section repeats those of the planners' make_result and NirPlanner.plan: each
    # public plan documents its own errors (numpydoc), as they reach the caller from here.
    def plan(
        self,
        start: Cell | int,
        goal: Cell | int,
        layers: Sequence[str] | str | None = None,
        planner: str = "swp",
        readout: str = "causal",
        delay_resolution: int = 1,
        backend: str = "engine",
        **options,
    ) -> PlanResult:
        """Plan from ``start`` to ``goal`` (``(row, col)`` cells).

        Parameters
        ----------
        start, goal : (row, col) or int
            Waypoint cells (or node ids).
        layers : sequence of str or str, optional
            Names of the layers to combine; None = current+obstacle+slope+blocked.
        planner : str
            Registered planner name (see :func:`spikenav.planners.available`).
        readout : str
            SWP readout, ``"causal"`` or ``"legacy"`` (ignored by other planners).
        delay_resolution : int
            k in ``delay = round(k * cost)``.
        backend : {"engine", "reference", "brian2"}
            Simulator of the SWP's wave (see :mod:`spikenav.swp.backends`): the event engine,
            the literal time-stepped Eqs. 1-4, or Brian2. All give the same first-spike times,
            path, ``spikes`` and ``synaptic_events``. Only the SWP has backends.

        Returns
        -------
        PlanResult

        Raises
        ------
        GraphError
            If a cell has no waypoint.
        NoPathError
            If the goal is unreachable.
        PlannerError
            On an unknown planner, readout or backend, or a backend other than the engine for
            another planner.
        Brian2MissingError
            With ``backend="brian2"`` when brian2 is not installed.
        QueryError
            If the start is the goal.
        """
        if planner == "swp" and backend == "engine" and readout == "causal" and not options:
            # the default SWP plan: one compiled call (swp.event.fastplan), prepared once per cost map
            fp = self._fast_default
            if fp is not None and layers is None and delay_resolution == 1:
                res = fp.plan(self, start, goal)
                if res:
                    return res
            res = self._plan_fast(start, goal, layers, delay_resolution)
            if res is not None:
                return res
        from spikenav.planners.base import PlannerError
        from spikenav.swp import backends

        backends.check_backend(backend)
        s, g = self.node(start), self.node(goal)
        if s == g:
            raise QueryError(f"start and goal are the same waypoint {self.graph.cell(s)}; nothing to plan")
        if backend != "engine":
            if planner != "swp":
                raise PlannerError(f"backend {backend!r} simulates the SWP; planner {planner!r} has no backends")
            if options:
                raise PlannerError(f"options {sorted(options)} are not supported with backend {backend!r}")
            return backends.plan(
                self.graph, self.costmap(layers, delay_resolution), s, g, backend=backend, readout=readout
            )
        if planner == "swp":
            options = {"readout": readout, **options}
        return self.planner(planner, layers, delay_resolution, **options).plan(s, g)

    def _plan_fast(self, start, goal, layers, delay_resolution) -> PlanResult | None:
        """The default SWP plan as one compiled call (:mod:`spikenav.swp.event.fastplan`); None: use
        the general path (unusual arguments, or an error to report).
        """
        default = layers is None and delay_resolution == 1
        if default:
            fp = self._fast_default
        else:
            try:
                key = (layers if layers is None or isinstance(layers, str) else tuple(layers), int(delay_resolution))
                hash(key)
            except (TypeError, ValueError):
                return None
            fp = self._fast.get(key)
        res: PlanResult | None | bool = fp.plan(self, start, goal) if fp is not None else False
        if res is not False and not isinstance(res, bool):
            return res
        try:  # first plan, or the model changed: prepare the plan for the current layers
            from spikenav.swp.event.fastplan import FAST_PLAN_MAX_NODES, FastPlan

            if not self.layers.version or self.graph.multi:
                # (a multigraph's parallel synapses: the general path scores the one that fired first)
                return None
            if self.metric and self.graph.n_nodes >= FAST_PLAN_MAX_NODES:
                from spikenav.swp.grid.goal import GoalPlan, NoGoalPlan

                cm = self.costmap(layers, delay_resolution)
                fp = GoalPlan.build(self, cm) or NoGoalPlan(self)  # not a grid model: the general path
            elif not 2 <= self.graph.n_nodes < FAST_PLAN_MAX_NODES:
                return None
            else:
                fp = FastPlan(self, self.costmap(layers, delay_resolution))
        except SpikenavError:  # bad layers or resolution: the general path reports it
            return None
        if default:
            self._fast_default = fp
        else:
            if len(self._fast) > 32:
                self._fast.clear()
            self._fast[key] = fp
        res = fp.plan(self, start, goal)
        return res if res is not False and not isinstance(res, bool) else None

    # ------------------------------------------------------------------ construction
    # Written out, not shared: WaypointGraph.grid's parameters (and the model's layers), spelled
    # out so the signature documents itself.
    @classmethod
    def grid(
        cls,
        rows: int,
        cols: int,
        spacing_m: float = 5.0,
        removed=(),
        origin=None,
        rotation_deg: float = 0.0,
        layers: Sequence[str] = STANDARD_LAYERS,
        meta: dict | None = None,
    ) -> Model:
        """An untrained model (every layer 1) on a grid."""
        graph = WaypointGraph.grid(rows, cols, spacing_m, removed=removed, origin=origin, rotation_deg=rotation_deg)
        return cls(graph, CostLayers(graph.n_edges, layers), meta=meta)
