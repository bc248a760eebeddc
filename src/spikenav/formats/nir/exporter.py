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

:func:`simulate_nir` is an independent time-stepped interpreter of such a graph; it reads
everything (weights, delays, thresholds, resets, ``dt``) from the ``NIRGraph`` object.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from spikenav._util.atomic import write_bytes_atomic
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
    """
    nir = require_nir()
    from spikenav._version import __version__

    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise NirExportError(f"dt must be a positive number, got {dt!r}")
    cm = model.costmap(layers, delay_resolution)
    g = model.graph
    n, m = g.n_nodes, g.n_edges
    if m == 0:
        raise NirExportError("the model has no synapses (edges): nothing to export")
    if n * m > MAX_DENSE_ENTRIES:
        raise NirExportError(f"{n} neurons x {m} synapses is too large for NIR's dense Linear nodes "
                             f"({n * m} > {MAX_DENSE_ENTRIES} entries per matrix)")
    src = np.asarray(g.edge_src, dtype=np.int64)
    dst = np.asarray(g.indices, dtype=np.int64)
    steps = np.asarray(cm.delays, dtype=np.int64)
    e = np.arange(m)
    fanout = np.zeros((m, n), np.float32)
    fanout[e, src] = 1.0
    fanin = np.zeros((n, m), np.float32)
    fanin[dst, e] = 1.0

    neuron_meta = {"waypoint_rowcol": np.asarray(g.rowcol, np.int64), "xy_m": np.asarray(g.xy, np.float64),
                   "beta": DEFAULT_BETA, "paper_threshold": 1.0}
    # Fire-once (module docstring, *Refractoriness*): no neuron can collect enough inputs after its spike.
    in_degree = np.bincount(dst, minlength=n)
    v_reset = np.minimum(float(DEFAULT_BETA), -in_degree.astype(np.float64))
    if g.latlon is not None:
        neuron_meta["latlon_deg"] = np.asarray(g.latlon, np.float64)
    nodes = {
        "input": nir.Input(input_type={"input": np.array([n])},
                           metadata={"description": "start stimulus: one spike on the start neuron's channel at t=0"}),
        "neurons": nir.IF(r=np.ones(n), v_threshold=np.full(n, NIR_THRESHOLD), v_reset=v_reset,
                          metadata=neuron_meta),
        "fanout": nir.Linear(weight=fanout, metadata={"description": "one-hot: channel e = spikes of edge_src[e]"}),
        "delays": nir.Delay(delay=steps.astype(np.float64) * dt,
                            metadata={"delay_steps": steps, "edge_src": src, "edge_dst": dst, "dt": dt,
                                      "cost_values": np.asarray(cm.values, np.float64)}),
        "fanin": nir.Linear(weight=fanin, metadata={"description": "one-hot: channel e adds into edge_dst[e]"}),
        "output": nir.Output(output_type={"output": np.array([n])},
                             metadata={"description": "spikes of the waypoint neurons"}),
    }
    edges = [("input", "neurons"), ("neurons", "fanout"), ("fanout", "delays"), ("delays", "fanin"),
             ("fanin", "neurons"), ("neurons", "output")]
    try:
        model_meta = json.dumps(model.meta, default=str)
    except (TypeError, ValueError):
        model_meta = "{}"
    meta = {
        "generator": "spikenav", "spikenav_version": __version__,
        "network": "Spiking Wavefront Planner (Espino, Bain, Krichmar 2024, Eqs. 1-4)",
        "layers": ",".join(cm.layers), "delay_resolution": int(cm.delay_resolution), "dt": dt,
        "n_neurons": int(n), "n_synapses": int(m), "beta": DEFAULT_BETA, "paper_threshold": 1.0,
        "nir_threshold": NIR_THRESHOLD, "delay_convention": DELAY_CONVENTION, "recovery": RECOVERY_NOTE,
        "model_meta_json": model_meta,
        "graph_shape": np.asarray(g.shape if g.shape is not None else (), np.int64),
        "graph_origin": np.asarray(g.origin if g.origin is not None else (), np.float64),
    }
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=meta)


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


@dataclass
class NirRun:
    """Result of :func:`run_nir`.

    Attributes
    ----------
    first_spike : int array
        First step at which each channel of the ``Output`` node spiked; -1 if none.
    goal_time : int
        Step at which the goal channel first spiked (the last simulated step of a full run).
    spikes_emitted : int
        Spikes of every ``IF`` neuron in steps ``0..goal_time``.
    synaptic_events : int
        Spikes leaving every ``Delay`` channel (arriving at their targets) in steps ``0..goal_time``.
    """

    first_spike: np.ndarray
    goal_time: int
    spikes_emitted: int
    synaptic_events: int


def simulate_nir(graph, source: int, steps: int, dt: float | None = None) -> np.ndarray:
    """First spike step of each output channel of a NIR graph (:func:`run_nir` without a goal).

    Parameters
    ----------
    graph : nir.NIRGraph
    source : int
        Input channel (neuron) receiving the stimulus.
    steps : int
        Number of steps simulated at most.
    dt : float, optional
        Step length in NIR time units; default ``graph.metadata["dt"]``, else 1.

    Returns
    -------
    int array
        First step at which each channel of the (single) ``Output`` node spiked; -1 if none.

    Raises
    ------
    NirExportError
        As :func:`run_nir`.
    """
    return run_nir(graph, source, goal=None, steps=steps, dt=dt).first_spike


def run_nir(graph, source: int, goal: int | None = None, steps: int | None = None, dt: float | None = None) -> NirRun:
    """Interpret a NIR graph in discrete time from a stimulus on ``source`` until ``goal`` spikes.

    Independent of the model: every parameter is read from ``graph``. Supported nodes: ``Input``,
    ``Output``, ``Linear``, ``Delay`` and ``IF``. Semantics per step ``t`` (NIR's, discretised
    with step ``dt``): edges and ``Linear`` are instantaneous, inputs into a node are summed;
    ``Delay`` outputs at ``t`` its input from step ``t - round(delay / dt)``; ``IF`` does
    ``v += r * input``, spikes where ``v > v_threshold`` and sets ``v = v_reset`` there. The
    stimulus is a single spike on channel ``source`` of the (single) ``Input`` node at ``t = 0``.
    Delays of at least one step break the recurrent loop; any other cycle is rejected. The run
    stops at the end of the step in which output channel ``goal`` first spikes, after ``steps``
    steps, or when no spike is left in any delay line (then nothing can change any more: IF
    neurons only move on input).

    Parameters
    ----------
    graph : nir.NIRGraph
    source : int
        Input channel (neuron) receiving the stimulus.
    goal : int, optional
        Output channel whose first spike ends the run.
    steps : int, optional
        Bound on the number of steps, ``t = 0 .. steps - 1``; default
        ``(outputs + 1) * (max delay steps + 1) + 1``, beyond any first-spike time of a
        fire-once network (a network that keeps re-firing would otherwise never stop).
    dt : float, optional
        Step length in NIR time units; default ``graph.metadata["dt"]``, else 1.

    Returns
    -------
    NirRun
        First-spike steps of the output channels and the spike / synaptic event counts.

    Raises
    ------
    NirExportError
        On unsupported nodes, non-integer delays, algebraic loops or bad arguments.
    """
    import scipy.sparse as sp

    nir = require_nir()
    nodes, edges = graph.nodes, [tuple(e) for e in graph.edges]
    if dt is None:
        dt = float((graph.metadata or {}).get("dt", 1.0))
    inputs = [k for k, v in nodes.items() if isinstance(v, nir.Input)]
    outputs = [k for k, v in nodes.items() if isinstance(v, nir.Output)]
    if len(inputs) != 1 or len(outputs) != 1:
        raise NirExportError(f"expected one Input and one Output node, got {len(inputs)} and {len(outputs)}")
    (inp,), (out,) = inputs, outputs
    n_in = int(np.prod(nodes[inp].input_type["input"]))
    if not 0 <= int(source) < n_in:
        raise NirExportError(f"source {source} out of range for an input of {n_in} channels")
    n_out = int(np.prod(nodes[out].output_type["output"]))
    if goal is not None and not 0 <= int(goal) < n_out:
        raise NirExportError(f"goal {goal} out of range for an output of {n_out} channels")

    preds = {k: [] for k in nodes}
    for a, b in edges:
        preds[b].append(a)
    lin, dly, neur = {}, {}, {}
    for k, node in nodes.items():
        if isinstance(node, nir.Linear):
            lin[k] = sp.csr_matrix(np.asarray(node.weight, np.float64))
        elif isinstance(node, nir.Delay):
            ks = np.asarray(node.delay, np.float64).ravel() / dt
            kk = np.rint(ks).astype(np.int64)
            if not np.allclose(ks, kk, atol=1e-6) or (kk.size and kk.min() < 0):
                raise NirExportError(f"delays of {k!r} are not non-negative multiples of dt={dt}")
            dly[k] = kk
        elif isinstance(node, nir.IF):
            neur[k] = (np.asarray(node.r, np.float64).ravel(), np.asarray(node.v_threshold, np.float64).ravel(),
                       np.asarray(node.v_reset, np.float64).ravel())
        elif not isinstance(node, (nir.Input, nir.Output)):
            raise NirExportError(f"simulate_nir does not interpret {type(node).__name__} nodes ({k!r})")

    # Delays of >= 1 step are read from their buffers at the start of a step: cut their outgoing
    # edges; the rest must be acyclic (topological order, Kahn).
    cut = {k for k, kk in dly.items() if kk.size == 0 or kk.min() >= 1}
    deps = {k: [p for p in preds[k] if p not in cut] for k in nodes}
    order, done = [], set(cut)
    pending = [k for k in nodes if k not in cut]
    while pending:
        ready = [k for k in pending if all(p in done for p in deps[k])]
        if not ready:
            raise NirExportError(f"algebraic loop (a cycle without delay) through {sorted(pending)}")
        order += ready
        done.update(ready)
        pending = [k for k in pending if k not in done]

    def summed(k, vals):
        ps = preds[k]
        if not ps:
            raise NirExportError(f"node {k!r} has no input")
        total = vals[ps[0]]
        for p in ps[1:]:
            total = total + vals[p]
        return total

    hist = {k: np.zeros((int(kk.max(initial=0)) + 1, kk.size)) for k, kk in dly.items()}
    v = {k: np.zeros(prm[0].size) for k, prm in neur.items()}
    stim = np.zeros(n_in)
    stim[int(source)] = 1.0
    first = np.full(n_out, -1, np.int64)
    spikes = events = 0
    in_flight = 0.0  # spikes written into delay lines and not yet delivered
    t = -1
    if steps is None:
        # Bounds every first-spike time of a fire-once network; stops networks that keep re-firing.
        steps = (n_out + 1) * (1 + max((int(kk.max(initial=0)) for kk in dly.values()), default=0)) + 1
    limit = int(steps)
    while t + 1 < limit:
        t += 1
        vals = {}
        for k in cut:
            h, kk = hist[k], dly[k]
            vals[k] = h[(t - kk) % len(h), np.arange(kk.size)]
            delivered = float(vals[k].sum())
            events += int(round(delivered))
            in_flight -= delivered
        for k in order:
            if k == inp:
                vals[k] = stim if t == 0 else np.zeros(n_in)
                continue
            x = summed(k, vals)
            if k in lin:
                vals[k] = lin[k] @ x
            elif k in neur:
                r, thr, reset = neur[k]
                v[k] += r * x
                z = v[k] > thr
                v[k][z] = reset[z]
                vals[k] = z.astype(np.float64)
                spikes += int(np.count_nonzero(z))
            elif k in dly:  # a zero-step delay somewhere (not produced by to_nir)
                h, kk = hist[k], dly[k]
                h[t % len(h)] = x
                vals[k] = h[(t - kk) % len(h), np.arange(kk.size)]
                events += int(round(float(vals[k].sum())))
            else:  # Output
                vals[k] = x
        for k in cut:
            x = summed(k, vals)
            hist[k][t % len(hist[k])] = x
            in_flight += float(np.sum(x))
        y = np.asarray(vals[out]).ravel()
        first[(y > 0) & (first < 0)] = t
        if goal is not None and first[int(goal)] >= 0:
            break
        if in_flight <= 0:
            break
    goal_time = int(first[int(goal)]) if goal is not None and first[int(goal)] >= 0 else t
    return NirRun(first, goal_time, spikes, events)
