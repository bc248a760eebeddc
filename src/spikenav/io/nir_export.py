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
  1), ``v_reset = beta = -10``, ``v_threshold = 0.5`` (see *Threshold* below).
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
(:func:`spikenav.swp.engine.full_wave`). Eq. 4 instead keeps one countdown per synapse; the
reference dynamics let a synapse that still carries a spike keep it when its neuron re-fires
(see :mod:`spikenav.swp.dynamics`), so all three agree on every first-spike time, whatever the
delays.

Threshold
---------
NIR's IF fires when ``v > v_threshold`` (strict); the paper's neuron fires at ``v >= 1``. With
unit weights ``v`` only takes integer values, so any threshold in ``[0, 1)`` with ``>`` is the
paper's ``>= 1``; 0.5 is used because it also gives the same result for simulators that test
``v >= v_threshold``. The paper's threshold (1) is kept in the graph metadata.

What of Eq. 2's recovery NIR can express
----------------------------------------
Expressed: the drop after a spike (``v_reset = beta = -10``). Not expressible with NIR's
primitives: the linear recovery of ``u`` by +1 per step back to 0 (no NIR neuron has a linear,
capped recovery; an ``LIF`` leak is exponential and would also leak the input), and Eq. 1's
``v(t+1) = u(t) + I(t+1)``, which forgets sub-threshold input after one step (NIR's IF keeps
integrating). So an exported neuron, after its spike, stays at ``-10 + (inputs received)`` and
fires again only after 11 further input spikes (never, when it has at most 10 in-neighbours, as
on 8-neighbour grids), whereas the SWP neuron may re-fire on an echo arriving more than 10 steps
later. Re-firings never change first-spike times (a neuron's first spike already reached all its
neighbours; every later spike arrives later), so the wavefront — the planner's output — is the
same; only the spike counts after each neuron's first spike differ.

:func:`simulate_nir` is an independent time-stepped interpreter of such a graph; it reads
everything (weights, delays, thresholds, resets, ``dt``) from the ``NIRGraph`` object.
"""

from __future__ import annotations

import json

import numpy as np

from ..errors import SpikenavError
from .atomic import atomic_path
from ..swp.dynamics import DEFAULT_BETA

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
    "Eq. 2 drop to beta after a spike is v_reset = beta. Not expressible in NIR: the linear recovery "
    "u += 1 per step up to 0, and Eq. 1's non-integrating v = u + I; exported neurons re-fire only "
    "after 11 more input spikes. First-spike times are unaffected."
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
    from .. import __version__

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
    if g.latlon is not None:
        neuron_meta["latlon_deg"] = np.asarray(g.latlon, np.float64)
    nodes = {
        "input": nir.Input(input_type={"input": np.array([n])},
                           metadata={"description": "start stimulus: one spike on the start neuron's channel at t=0"}),
        "neurons": nir.IF(r=np.ones(n), v_threshold=np.full(n, NIR_THRESHOLD), v_reset=np.full(n, float(DEFAULT_BETA)),
                          metadata=neuron_meta),
        "fanout": nir.Linear(weight=fanout, metadata={"description": "one-hot: channel e = spikes of edge_src[e]"}),
        "delays": nir.Delay(delay=steps.astype(np.float64) * dt,
                            metadata={"delay_steps": steps, "edge_src": src, "edge_dst": dst, "dt": dt}),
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
    nir = require_nir()
    graph = to_nir(model, layers=layers, delay_resolution=delay_resolution, dt=dt)
    try:
        with atomic_path(path) as tmp:
            nir.write(tmp, graph)
    except OSError as exc:
        raise NirExportError(f"cannot write {path}: {exc.strerror or exc}") from None
    return graph


def simulate_nir(graph, source: int, steps: int, dt: float | None = None) -> np.ndarray:
    """Interpret a NIR graph in discrete time and return each output channel's first spike step.

    Independent of the model: every parameter is read from ``graph``. Supported nodes: ``Input``,
    ``Output``, ``Linear``, ``Delay`` and ``IF``. Semantics per step ``t`` (NIR's, discretised
    with step ``dt``): edges and ``Linear`` are instantaneous, inputs into a node are summed;
    ``Delay`` outputs at ``t`` its input from step ``t - round(delay / dt)``; ``IF`` does
    ``v += r * input``, spikes where ``v > v_threshold`` and sets ``v = v_reset`` there. The
    stimulus is a single spike on channel ``source`` of the (single) ``Input`` node at ``t = 0``.
    Delays of at least one step break the recurrent loop; any other cycle is rejected.

    Parameters
    ----------
    graph : nir.NIRGraph
    source : int
        Input channel (neuron) receiving the stimulus.
    steps : int
        Number of steps simulated, ``t = 0 .. steps - 1`` (stops early once every output
        channel has spiked).
    dt : float, optional
        Step length in NIR time units; default ``graph.metadata["dt"]``, else 1.

    Returns
    -------
    int array
        First step at which each channel of the (single) ``Output`` node spiked; -1 if none.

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
    first = None
    for t in range(int(steps)):
        vals = {}
        for k in cut:
            h, kk = hist[k], dly[k]
            vals[k] = h[(t - kk) % len(h), np.arange(kk.size)]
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
            elif k in dly:  # a zero-step delay somewhere (not produced by to_nir)
                h, kk = hist[k], dly[k]
                h[t % len(h)] = x
                vals[k] = h[(t - kk) % len(h), np.arange(kk.size)]
            else:  # Output
                vals[k] = x
        for k in cut:
            hist[k][t % len(hist[k])] = summed(k, vals)
        y = np.asarray(vals[out]).ravel()
        if first is None:
            first = np.full(y.size, -1, np.int64)
        first[(y > 0) & (first < 0)] = t
        if np.all(first >= 0):
            break
    if first is None:
        first = np.full(int(np.prod(nodes[out].output_type["output"])), -1, np.int64)
    return first
