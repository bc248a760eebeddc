"""Rebuild the Spiking Wavefront Planner from a NIR graph written by :func:`~spikenav.formats.nir.exporter.export_nir`.

:func:`from_nir` reads the network itself — synapses from the one-hot ``fanout`` / ``fanin``
weights, integer delays from ``delays.delay / dt`` — and the waypoint geometry and float costs
from the metadata (``neurons.metadata``: ``waypoint_rowcol``, ``xy_m``, ``latlon_deg``;
``delays.metadata["cost_values"]``; graph ``graph_shape`` / ``graph_origin``; see
:mod:`spikenav.formats.nir.exporter`). The metadata copies of the synapse list (``edge_src``,
``edge_dst``, ``delay_steps``) must agree with the weights, so a file edited inconsistently is
refused rather than planned on.

The result, a :class:`NirPlanner`, plans on the imported network with any SWP backend and, by
default, with ``backend="nir"``: the NIR graph itself interpreted step by step
(:func:`~spikenav.formats.nir.interpreter.run_nir`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spikenav.core.graph import GraphError, WaypointGraph
from spikenav.core.layers import CostMap
from spikenav.formats.nir.exporter import NirExportError, require_nir
from spikenav.formats.nir.interpreter import run_nir
from spikenav.swp.wave import Wave

#: Backends of :meth:`NirPlanner.plan`: the NIR interpreter plus those of :mod:`spikenav.swp.backends`.
NIR_BACKENDS = ("nir", "engine", "reference", "brian2")

_NODES = ("input", "neurons", "fanout", "delays", "fanin", "output")


def _one_hot_columns(weight: np.ndarray, axis: int, name: str) -> np.ndarray:
    """Index of the single 1 along ``axis`` of each slice of a one-hot matrix."""
    w = np.asarray(weight, np.float64)
    if not np.all((w == 0) | (w == 1)) or not np.all(w.sum(axis=axis) == 1):
        raise NirExportError(f"{name!r} is not a one-hot matrix (one weight 1 per synapse)")
    return np.argmax(w, axis=axis).astype(np.int64)


def _meta_array(meta: dict, key: str, owner: str, dtype, required: bool = True):
    if key not in meta:
        if required:
            raise NirExportError(f"NIR graph lacks {owner}.metadata[{key!r}] (not written by spikenav export-nir?)")
        return None
    return np.asarray(meta[key], dtype)


class NirPlanner:
    """The SWP rebuilt from a NIR graph: plans like :meth:`spikenav.Model.plan`.

    Parameters
    ----------
    nir_graph : nir.NIRGraph
        A graph written by :func:`~spikenav.formats.nir.exporter.export_nir`.

    Attributes
    ----------
    nir_graph : nir.NIRGraph
    graph : WaypointGraph
        Waypoints and synapses (edge order = the NIR synapse channels, which are CSR order).
    costmap : CostMap
        ``delays`` from the NIR Delay node; ``values`` from the metadata (the delays themselves
        when the file carries no float costs).
    dt : float
        NIR time units per SWP step.

    Raises
    ------
    NirExportError
        If the graph is not an exported SWP (missing nodes or metadata, weights that are not
        one-hot, delays that are not positive multiples of ``dt``, inconsistent metadata).
    """

    def __init__(self, nir_graph):
        nir = require_nir()
        nodes = nir_graph.nodes
        missing = [k for k in _NODES if k not in nodes]
        if missing:
            raise NirExportError(f"not an exported SWP network: NIR nodes {missing} are missing")
        kinds = {
            "input": nir.Input,
            "neurons": nir.IF,
            "fanout": nir.Linear,
            "delays": nir.Delay,
            "fanin": nir.Linear,
            "output": nir.Output,
        }
        for k, kind in kinds.items():
            if not isinstance(nodes[k], kind):
                raise NirExportError(f"NIR node {k!r} is a {type(nodes[k]).__name__}, expected {kind.__name__}")
        meta = dict(nir_graph.metadata or {})
        self.dt = dt = float(meta.get("dt", 1.0))
        fanout = np.asarray(nodes["fanout"].weight)
        fanin = np.asarray(nodes["fanin"].weight)
        m, n = fanout.shape
        if fanin.shape != (n, m):
            raise NirExportError(f"fanin is {fanin.shape}, expected {(n, m)} for fanout {fanout.shape}")
        src = _one_hot_columns(fanout, 1, "fanout")
        dst = _one_hot_columns(fanin, 0, "fanin")
        steps_f = np.asarray(nodes["delays"].delay, np.float64).ravel() / dt
        steps = np.rint(steps_f).astype(np.int64)
        if steps.size != m or not np.allclose(steps_f, steps, atol=1e-6) or (m and steps.min() < 1):
            raise NirExportError(f"delays are not {m} positive integer multiples of dt={dt}")
        dmeta = dict(nodes["delays"].metadata or {})
        for key, arr in (("edge_src", src), ("edge_dst", dst), ("delay_steps", steps)):
            if key in dmeta and not np.array_equal(np.asarray(dmeta[key], np.int64), arr):
                raise NirExportError(f"delays.metadata[{key!r}] disagrees with the network's weights")
        order = np.lexsort((dst, src))
        if not np.array_equal(order, np.arange(m)):
            raise NirExportError("synapse channels are not in CSR order (by source, then target)")

        nmeta = dict(nodes["neurons"].metadata or {})
        rowcol = _meta_array(nmeta, "waypoint_rowcol", "neurons", np.int64).reshape(-1, 2)
        xy = _meta_array(nmeta, "xy_m", "neurons", np.float64).reshape(-1, 2)
        latlon = _meta_array(nmeta, "latlon_deg", "neurons", np.float64, required=False)
        shape = np.asarray(meta.get("graph_shape", ()), np.int64).ravel()
        origin = np.asarray(meta.get("graph_origin", ()), np.float64).ravel()
        if len(rowcol) != n:
            raise NirExportError(f"{len(rowcol)} waypoints in the metadata for {n} neurons")
        indptr = np.concatenate([[0], np.cumsum(np.bincount(src, minlength=n))]).astype(np.int64)
        try:
            self.graph = WaypointGraph(
                rowcol,
                xy,
                indptr,
                dst,
                latlon=latlon,
                origin=(float(origin[0]), float(origin[1])) if origin.size == 2 else None,
                shape=(int(shape[0]), int(shape[1])) if shape.size == 2 else None,
            )
        except GraphError as exc:
            raise NirExportError(f"the NIR network is not a waypoint graph: {exc}") from None
        values = dmeta.get("cost_values")
        values = steps.astype(np.float64) if values is None else np.asarray(values, np.float64).ravel()
        if values.size != m:
            raise NirExportError(f"delays.metadata['cost_values'] has {values.size} entries for {m} synapses")
        layers = tuple(x for x in str(meta.get("layers", "nir")).split(",") if x)
        self.costmap = CostMap(values.copy(), steps.copy(), layers, int(meta.get("delay_resolution", 1)))
        self.nir_graph = nir_graph

    def __repr__(self) -> str:
        return f"NirPlanner({self.graph!r}, layers={list(self.costmap.layers)})"

    def node(self, where) -> int:
        """Node id from ``(row, col)`` (or an id, passed through after a range check)."""
        if isinstance(where, (int, np.integer)) and not isinstance(where, bool):
            if not 0 <= int(where) < self.graph.n_nodes:
                raise GraphError(f"node id {where} out of range")
            return int(where)
        return self.graph.node(where)

    # Its Raises section repeats Model.plan's: the same errors reach the caller of either plan.
    def plan(self, start, goal, backend: str = "nir", readout: str = "causal"):
        """Plan from ``start`` to ``goal`` on the imported network.

        Parameters
        ----------
        start, goal : (row, col) or int
        backend : {"nir", "engine", "reference", "brian2"}
            ``"nir"`` interprets the NIR graph itself (:func:`~spikenav.formats.nir.interpreter.run_nir`);
            the others simulate the rebuilt network (:mod:`spikenav.swp.backends`).
        readout : {"causal", "legacy"}

        Returns
        -------
        PlanResult
            With first-spike times, ``spikes`` and ``synaptic_events`` as every backend reports them.

        Raises
        ------
        GraphError
            If a cell has no waypoint.
        NoPathError
            If the goal is unreachable.
        PlannerError
            On an unknown backend or readout.
        QueryError
            If the start is the goal.
        """
        from spikenav.core.errors import NoPathError, QueryError
        from spikenav.planners.base import PlannerError, make_result
        from spikenav.swp import backends
        from spikenav.swp.readout import READOUTS

        s, g = self.node(start), self.node(goal)
        if s == g:
            raise QueryError(f"start and goal are the same waypoint {self.graph.cell(s)}; nothing to plan")
        if backend != "nir":
            backends.check_backend(backend)
            return backends.plan(self.graph, self.costmap, s, g, backend=backend, readout=readout)
        if readout not in READOUTS:
            raise PlannerError(f"unknown readout {readout!r}; choose causal or legacy")
        run = run_nir(self.nir_graph, s, goal=g)
        if run.first_spike[g] < 0:
            raise NoPathError(f"no path from {self.graph.cell(s)} to {self.graph.cell(g)}")
        wave = Wave(run.first_spike, run.goal_time, run.spikes_emitted, run.synaptic_events)
        nodes = backends.read_path(self.graph, self.costmap.delays, wave, s, g, readout)
        return make_result(
            self.graph,
            self.costmap,
            [int(v) for v in nodes],
            "swp",
            spikes=wave.spikes_emitted,
            synaptic_events=wave.synaptic_events,
            steps=wave.goal_time,
            first_spike=wave.first_spike,
        )


def from_nir(path_or_graph) -> NirPlanner:
    """Rebuild the SWP planner from a NIR file (or an in-memory ``nir.NIRGraph``).

    Parameters
    ----------
    path_or_graph : str, Path or nir.NIRGraph
        A file written by ``spikenav export-nir`` / :func:`~spikenav.formats.nir.exporter.export_nir`.

    Returns
    -------
    NirPlanner

    Raises
    ------
    NirExportError
        If ``nir`` is missing, the file cannot be read, or it is not an exported SWP network.

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nir import from_nir, to_nir
    >>> model = Model.grid(2, 3)
    >>> planner = from_nir(to_nir(model))
    >>> planner.plan((0, 0), (1, 2)).path == model.plan((0, 0), (1, 2)).path
    True
    """
    nir = require_nir()
    if isinstance(path_or_graph, (str, Path)):
        path = Path(path_or_graph)
        if not path.is_file():
            raise NirExportError(f"{path}: no such NIR file")
        try:
            graph = nir.read(path)
        except Exception as exc:  # h5py/nir raise many types on a corrupt file; report them as one
            raise NirExportError(f"{path}: cannot read as NIR ({type(exc).__name__}: {exc})") from None
    else:
        graph = path_or_graph
    return NirPlanner(graph)
