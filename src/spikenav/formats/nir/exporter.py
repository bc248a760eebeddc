"""Export a model's Spiking Wavefront Planner network to NIR, and interpret it back.

NIR (the Neuromorphic Intermediate Representation, PyPI ``nir``) describes a network as a
graph of continuous-time primitives joined by identity edges; several edges into one node
are summed. :func:`to_nir` builds this graph (node names in quotes)::

    "input" ──> "neurons" (IF, n) ──> "fanout" (Linear m×n) ──> "delays" (Delay, m)
                   ^    │                                             │
                   │    └──> "output"                                 v
                   └───────────────────────────────────────── "fanin" (Linear n×m)

* ``"input"`` (n channels) carries the start stimulus: one spike on the start neuron's channel
  at ``t = 0`` (the paper sets ``v_start = 1``).
* ``"neurons"``: one IF neuron per waypoint, ``r = 1`` (each spike raises ``v`` by its weight,
  1), ``v_reset = min(beta, -in_degree)`` (``beta = -10``; see *Refractoriness*),
  ``v_threshold = 0.5`` (see *Threshold* below).
* ``"fanout"``: one-hot ``m × n``, row ``e`` copies the spikes of synapse ``e``'s source neuron,
  so every synapse gets its own channel (NIR's ``Delay`` is element-wise, one delay per channel).
* ``"delays"``: ``delay[e] = D_e * dt``, in NIR time units.
* ``"fanin"``: one-hot ``n × m``, column ``e`` adds synapse ``e``'s channel into its target.
  Every weight is 1, as in the SWP.

Delay mapping
-------------
SWP convention (:mod:`spikenav.swp.dynamics`): a spike fired at step ``t`` across a synapse of
delay ``D`` arrives, and fires a resting target, at step ``t + D``. NIR's ``Delay`` is
``y(t) = x(t - tau)`` and Linear nodes and edges are instantaneous, so ``tau = D * dt`` gives
exactly ``t_target = t_source + D * dt``: first-spike times in NIR time are the SWP's times
``* dt`` (the least total delay from the start). A discrete simulator that adds latency — say
``L`` steps of ``dt`` around the loop neurons → fanout → delays → fanin → neurons (e.g. one step
per node it evaluates from the previous step's outputs) — reproduces the SWP only after
subtracting it: set ``delay = (D - L) * dt`` (possible while ``L <= min D``). The graph's
metadata records the convention (``delay_convention``) and the integer delays
(``delays.metadata["delay_steps"]``).

A NIR ``Delay`` is a delay line: every spike is delayed independently, as in the event engine
(:func:`spikenav.swp.event.engine.full_wave`). Eq. 4 instead keeps one countdown per synapse; the
reference dynamics let a synapse that still carries a spike keep it when its neuron re-fires
(see :mod:`spikenav.swp.dynamics`), so all three agree on every first-spike time, whatever the
delays.

Threshold
---------
NIR's IF fires when ``v > v_threshold`` (strict); the paper's neuron fires at ``v >= 1``. With
unit weights ``v`` only takes integer values, so any threshold in ``[0, 1)`` with ``>`` is the
paper's ``>= 1``; 0.5 is used because it also gives the same result for simulators that test
``v >= v_threshold``. The paper's threshold (1) is kept in the graph metadata.

Refractoriness: a fire-once network
-----------------------------------
Each neuron's ``v_reset`` is ``min(beta, -in_degree)`` (``beta = -10``, so ``-10`` on
8-neighbour grids). After its spike a neuron receives at most ``in_degree - 1`` further inputs
(each synapse carries each spike of its source once, and the input that fired it is consumed),
so ``v`` stays below 0 and the neuron never fires again: the exported network is the fire-once
SWP whose spikes and synaptic events :mod:`spikenav.swp.neurocost` defines, and a NIR simulator
counts exactly what the other backends count. Not expressible with NIR's primitives, and not
needed for the plan: Eq. 2's linear recovery of ``u`` by +1 per step back to 0 (no NIR neuron
has a linear, capped recovery; an ``LIF`` leak is exponential and would also leak the input),
and Eq. 1's ``v(t+1) = u(t) + I(t+1)``, which forgets sub-threshold input after one step (NIR's
IF keeps integrating; with unit weights a resting neuron fires on its first input, so nothing is
ever held below threshold before the first spike). The paper's neuron may re-fire on echoes
arriving more than 10 steps after its spike; re-firings never change a first-spike time (a
neuron's first spike already reached all its neighbours; every later spike arrives later).

Start input and readout
-----------------------
The start is one spike on the start neuron's channel of ``"input"`` at ``t = 0``; the
planner's answer is each output channel's first spike time (``t / dt`` steps = least total
delay), from which the path is read back by :mod:`spikenav.swp.readout` (the causal readout
needs the waypoint geometry stored in ``neurons.metadata``). The plan ends at the goal
channel's first spike.

What a target must support
--------------------------
``IF`` neurons (strict threshold, reset to ``v_reset``), ``Linear`` with one-hot weights (or,
equivalently, one synapse per fan-out entry), a per-channel ``Delay`` of integer multiples of
``dt`` up to ``max(D) * dt`` (10 steps at delay resolution 1, ``10 k`` at resolution ``k``),
recurrent edges, and a spike input at ``t = 0``. Monitoring the first spike per neuron is enough
to read the plan out.

Metadata
--------
Graph: ``layers``, ``delay_resolution``, ``dt``, ``beta``, ``paper_threshold``, the conventions
above, ``graph_shape`` and ``graph_origin`` (``[]`` if none). ``neurons``: ``waypoint_rowcol``,
``xy_m`` and, for geodetic maps, ``latlon_deg``. ``delays``: ``delay_steps``, ``edge_src``,
``edge_dst`` and ``cost_values`` (the combined float costs, for scoring paths).
:func:`spikenav.from_nir` rebuilds a planner from the weights, delays and this metadata.

:func:`~spikenav.formats.nir.interpreter.simulate_nir` is an independent time-stepped interpreter
of such a graph; it reads everything (weights, delays, thresholds, resets, ``dt``) from the
``NIRGraph`` object.
"""

from __future__ import annotations

import json

import numpy as np

from spikenav._util.atomic import write_bytes_atomic
from spikenav._version import __version__
from spikenav.core.errors import SpikenavError
from spikenav.swp.dynamics import DEFAULT_BETA

#: NIR has no sparse Linear: the two one-hot matrices are dense ``n × m``. Refuse beyond this
#: many entries per matrix (float32: 4 bytes each) instead of exhausting memory.
MAX_DENSE_ENTRIES = 100_000_000

#: IF threshold used in the export (see the module docstring, *Threshold*).
NIR_THRESHOLD = 0.5

#: Mapping recorded in the graph metadata.
DELAY_CONVENTION = (
    "SWP: a spike fired at step t across a synapse of delay D (integer steps) arrives and fires a "
    "resting target at step t + D. NIR: delays.delay[e] = D[e] * dt (time units); Linear nodes and "
    "edges add no latency, so first-spike time = least total delay * dt. A simulator adding L steps "
    "around the loop neurons->fanout->delays->fanin->neurons needs delay = (D - L) * dt."
)
RECOVERY_NOTE = (
    "Fire-once: v_reset = min(beta, -in_degree), so a neuron never gets enough inputs after its spike to "
    "fire again (the network whose spikes and synaptic events spikenav counts). Not expressible in NIR: "
    "Eq. 2's linear recovery u += 1 per step up to 0 and Eq. 1's non-integrating v = u + I. "
    "First-spike times are unaffected."
)


class NirExportError(SpikenavError, ValueError):
    """The model cannot be exported to NIR, or a NIR graph cannot be interpreted."""


def require_nir():
    """Import :mod:`nir`, or raise :class:`NirExportError` telling how to install it."""
    try:
        import nir
    except ImportError:
        raise NirExportError("NIR export needs the `nir` package: pip install 'nir>=1.0'") from None
    return nir


def to_nir(model, layers=None, delay_resolution: int = 1, dt: float = 1.0):
    """The model's SWP network as a NIR graph (see the module docstring for the mapping).

    Parameters
    ----------
    model : spikenav.Model
    layers : str or sequence of str, optional
        Cost layers combined into the delays (as :meth:`spikenav.Model.costmap`).
    delay_resolution : int
        ``k`` in ``D = round(k * cost)``.
    dt : float
        Duration of one SWP step in NIR time units; delays are ``D * dt``.

    Returns
    -------
    nir.NIRGraph
        Nodes ``input``, ``neurons``, ``fanout``, ``delays``, ``fanin``, ``output``.

    Raises
    ------
    NirExportError
        If ``nir`` is missing, ``dt`` is not positive, the model has no synapses, or the dense
        one-hot matrices would exceed :data:`MAX_DENSE_ENTRIES`.
    LayerError
        On an unknown layer or a bad delay resolution.

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nir import to_nir
    >>> graph = to_nir(Model.grid(2, 2))
    >>> sorted(graph.nodes), graph.nodes["delays"].delay.tolist()
    (['delays', 'fanin', 'fanout', 'input', 'neurons', 'output'], [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    """
    nir = require_nir()
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise NirExportError(f"dt must be a positive number, got {dt!r}")
    cm = model.costmap(layers, delay_resolution)
    g = model.graph
    n, m = g.n_nodes, g.n_edges
    if m == 0:
        raise NirExportError("the model has no synapses (edges): nothing to export")
    if n * m > MAX_DENSE_ENTRIES:
        raise NirExportError(
            f"{n} neurons x {m} synapses is too large for NIR's dense Linear nodes "
            f"({n * m} > {MAX_DENSE_ENTRIES} entries per matrix)"
        )
    nodes = _nir_nodes(nir, g, cm, dt)
    edges = [
        ("input", "neurons"),
        ("neurons", "fanout"),
        ("fanout", "delays"),
        ("delays", "fanin"),
        ("fanin", "neurons"),
        ("neurons", "output"),
    ]
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=_graph_meta(model, cm, dt))


def _nir_nodes(nir, g, cm, dt: float) -> dict:
    """The six NIR nodes of the SWP network (module docstring): neurons, one-hot fan-out and fan-in, delays."""
    n, m = g.n_nodes, g.n_edges
    src = np.asarray(g.edge_src, dtype=np.int64)
    dst = np.asarray(g.indices, dtype=np.int64)
    steps = np.asarray(cm.delays, dtype=np.int64)
    e = np.arange(m)
    fanout = np.zeros((m, n), np.float32)
    fanout[e, src] = 1.0
    fanin = np.zeros((n, m), np.float32)
    fanin[dst, e] = 1.0
    # Fire-once (module docstring, *Refractoriness*): no neuron can collect enough inputs after its spike.
    in_degree = np.bincount(dst, minlength=n)
    v_reset = np.minimum(float(DEFAULT_BETA), -in_degree.astype(np.float64))
    nodes = {
        "input": nir.Input(
            input_type={"input": np.array([n])},
            metadata={"description": "start stimulus: one spike on the start neuron's channel at t=0"},
        ),
        "neurons": nir.IF(
            r=np.ones(n), v_threshold=np.full(n, NIR_THRESHOLD), v_reset=v_reset, metadata=_neuron_meta(g)
        ),
        "fanout": nir.Linear(weight=fanout, metadata={"description": "one-hot: channel e = spikes of edge_src[e]"}),
        "delays": nir.Delay(
            delay=steps.astype(np.float64) * dt,
            metadata={
                "delay_steps": steps,
                "edge_src": src,
                "edge_dst": dst,
                "dt": dt,
                "cost_values": np.asarray(cm.values, np.float64),
            },
        ),
        "fanin": nir.Linear(weight=fanin, metadata={"description": "one-hot: channel e adds into edge_dst[e]"}),
        "output": nir.Output(
            output_type={"output": np.array([n])}, metadata={"description": "spikes of the waypoint neurons"}
        ),
    }
    return nodes


def _neuron_meta(g) -> dict:
    """The waypoint geometry the causal readout needs, kept on the ``neurons`` node."""
    meta = {
        "waypoint_rowcol": np.asarray(g.rowcol, np.int64),
        "xy_m": np.asarray(g.xy, np.float64),
        "beta": DEFAULT_BETA,
        "paper_threshold": 1.0,
    }
    if g.latlon is not None:
        meta["latlon_deg"] = np.asarray(g.latlon, np.float64)
    return meta


def _graph_meta(model, cm, dt: float) -> dict:
    """The graph's metadata: the conventions of the mapping and what a planner is rebuilt from."""
    g = model.graph
    try:
        model_meta = json.dumps(model.meta, default=str)
    except (TypeError, ValueError):
        model_meta = "{}"
    return {
        "generator": "spikenav",
        "spikenav_version": __version__,
        "network": "Spiking Wavefront Planner (Espino, Bain, Krichmar 2024, Eqs. 1-4)",
        "layers": ",".join(cm.layers),
        "delay_resolution": int(cm.delay_resolution),
        "dt": dt,
        "n_neurons": int(g.n_nodes),
        "n_synapses": int(g.n_edges),
        "beta": DEFAULT_BETA,
        "paper_threshold": 1.0,
        "nir_threshold": NIR_THRESHOLD,
        "delay_convention": DELAY_CONVENTION,
        "recovery": RECOVERY_NOTE,
        "model_meta_json": model_meta,
        "graph_shape": np.asarray(g.shape if g.shape is not None else (), np.int64),
        "graph_origin": np.asarray(g.origin if g.origin is not None else (), np.float64),
    }


def export_nir(model, path, layers=None, delay_resolution: int = 1, dt: float = 1.0):
    """Write :func:`to_nir`'s graph to ``path`` (HDF5 via ``nir.write``), atomically.

    The file is written under a temporary name in the target directory, fsynced and renamed
    over ``path``: a reader never sees a partial file and a failure leaves an old file intact.

    Returns
    -------
    nir.NIRGraph
        The graph that was written.

    Raises
    ------
    NirExportError
        As :func:`to_nir`, or when the file cannot be written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav import Model
    >>> from spikenav.formats.nir import export_nir, from_nir
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "swp.nir"
    >>> _ = export_nir(Model.grid(2, 2), path)
    >>> from_nir(path).plan((0, 0), (1, 1)).path[-1]
    (1, 1)
    """
    import io

    nir = require_nir()
    graph = to_nir(model, layers=layers, delay_resolution=delay_resolution, dt=dt)
    # HDF5 writes into memory (h5py's file-like driver), never into the file system: a full
    # disk cannot crash the HDF5 library or make it print its error stack. The bytes are then
    # written atomically, which reports a full disk as one line and leaves no temporary file.
    buf = io.BytesIO()
    try:
        nir.write(buf, graph)
    except (OSError, ValueError, RuntimeError, TypeError) as exc:
        raise NirExportError(f"cannot encode the NIR graph for {path}: {exc}") from None
    try:
        write_bytes_atomic(path, buf.getvalue())
    except SpikenavError:
        raise
    except OSError as exc:
        raise NirExportError(f"cannot write {path}: {exc.strerror or exc}") from None
    return graph
