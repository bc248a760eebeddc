"""An independent discrete-time interpreter of NIR graphs (the export's check, and ``backend="nir"``).

Every parameter (weights, delays, thresholds, resets, ``dt``) is read from the ``NIRGraph``
object, never from the model it was exported from, so running an exported graph here checks
the export (:mod:`spikenav.formats.nir.exporter`) against the SWP engines.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from spikenav.formats.nir.exporter import NirExportError, require_nir

FloatArray = npt.NDArray[np.float64]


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


@dataclass
class _Program:
    """A NIR graph compiled for stepping: its nodes' parameters and the order they are evaluated in."""

    inp: str
    out: str
    n_in: int
    n_out: int
    preds: dict[str, list[str]]
    lin: dict = field(default_factory=dict)  # name -> scipy CSR weight
    dly: dict[str, np.ndarray] = field(default_factory=dict)  # name -> integer delay steps per channel
    neur: dict[str, tuple[FloatArray, FloatArray, FloatArray]] = field(default_factory=dict)  # r, threshold, reset
    cut: set[str] = field(default_factory=set)  # delays of >= 1 step: read from their buffers first
    order: list[str] = field(default_factory=list)

    def summed(self, k: str, vals: dict) -> np.ndarray:
        """The sum of the inputs into node ``k`` (NIR adds every edge into a node)."""
        ps = self.preds[k]
        if not ps:
            raise NirExportError(f"node {k!r} has no input")
        total = vals[ps[0]]
        for p in ps[1:]:
            total = total + vals[p]
        return total


def _compile(graph, nir, dt: float, source: int, goal: int | None) -> _Program:
    nodes, edges = graph.nodes, [tuple(e) for e in graph.edges]
    inputs = [k for k, v in nodes.items() if isinstance(v, nir.Input)]
    outputs = [k for k, v in nodes.items() if isinstance(v, nir.Output)]
    if len(inputs) != 1 or len(outputs) != 1:
        raise NirExportError(f"expected one Input and one Output node, got {len(inputs)} and {len(outputs)}")
    (inp,), (out,) = inputs, outputs
    preds: dict[str, list[str]] = {k: [] for k in nodes}
    for a, b in edges:
        preds[b].append(a)
    prog = _Program(
        inp, out, int(np.prod(nodes[inp].input_type["input"])), int(np.prod(nodes[out].output_type["output"])), preds
    )
    if not 0 <= int(source) < prog.n_in:
        raise NirExportError(f"source {source} out of range for an input of {prog.n_in} channels")
    if goal is not None and not 0 <= int(goal) < prog.n_out:
        raise NirExportError(f"goal {goal} out of range for an output of {prog.n_out} channels")
    _read_parameters(prog, nodes, nir, dt)
    _order_nodes(prog, nodes)
    return prog


def _read_parameters(prog: _Program, nodes: dict, nir, dt: float) -> None:
    import scipy.sparse as sp

    for k, node in nodes.items():
        if isinstance(node, nir.Linear):
            prog.lin[k] = sp.csr_matrix(np.asarray(node.weight, np.float64))
        elif isinstance(node, nir.Delay):
            ks = np.asarray(node.delay, np.float64).ravel() / dt
            kk = np.rint(ks).astype(np.int64)
            if not np.allclose(ks, kk, atol=1e-6) or (kk.size and kk.min() < 0):
                raise NirExportError(f"delays of {k!r} are not non-negative multiples of dt={dt}")
            prog.dly[k] = kk
        elif isinstance(node, nir.IF):
            prog.neur[k] = (
                np.asarray(node.r, np.float64).ravel(),
                np.asarray(node.v_threshold, np.float64).ravel(),
                np.asarray(node.v_reset, np.float64).ravel(),
            )
        elif not isinstance(node, (nir.Input, nir.Output)):
            raise NirExportError(f"simulate_nir does not interpret {type(node).__name__} nodes ({k!r})")


def _order_nodes(prog: _Program, nodes: dict) -> None:
    """Delays of >= 1 step are read from their buffers at the start of a step: cut their outgoing
    edges; the rest must be acyclic (topological order, Kahn).
    """
    prog.cut = {k for k, kk in prog.dly.items() if kk.size == 0 or kk.min() >= 1}
    deps = {k: [p for p in prog.preds[k] if p not in prog.cut] for k in nodes}
    done = set(prog.cut)
    pending = [k for k in nodes if k not in prog.cut]
    while pending:
        ready = [k for k in pending if all(p in done for p in deps[k])]
        if not ready:
            raise NirExportError(f"algebraic loop (a cycle without delay) through {sorted(pending)}")
        prog.order += ready
        done.update(ready)
        pending = [k for k in pending if k not in done]


@dataclass
class _State:
    """What changes while the graph runs: delay-line buffers, membrane potentials and the counts."""

    hist: dict[str, FloatArray]
    v: dict[str, FloatArray]
    stim: FloatArray
    first: np.ndarray
    spikes: int = 0
    events: int = 0
    in_flight: float = 0.0  # spikes written into delay lines and not yet delivered


def _step(prog: _Program, st: _State, t: int) -> np.ndarray:
    """Advance the graph by step ``t``; returns the output node's values."""
    vals: dict[str, np.ndarray] = {}
    for k in prog.cut:
        h, kk = st.hist[k], prog.dly[k]
        vals[k] = h[(t - kk) % len(h), np.arange(kk.size)]
        delivered = float(vals[k].sum())
        st.events += int(round(delivered))
        st.in_flight -= delivered
    for k in prog.order:
        if k == prog.inp:
            vals[k] = st.stim if t == 0 else np.zeros(prog.n_in)
            continue
        x = prog.summed(k, vals)
        if k in prog.lin:
            vals[k] = prog.lin[k] @ x
        elif k in prog.neur:
            r, thr, reset = prog.neur[k]
            st.v[k] += r * x
            z = st.v[k] > thr
            st.v[k][z] = reset[z]
            vals[k] = z.astype(np.float64)
            st.spikes += int(np.count_nonzero(z))
        elif k in prog.dly:  # a zero-step delay somewhere (not produced by to_nir)
            h, kk = st.hist[k], prog.dly[k]
            h[t % len(h)] = x
            vals[k] = h[(t - kk) % len(h), np.arange(kk.size)]
            st.events += int(round(float(vals[k].sum())))
        else:  # Output
            vals[k] = x
    for k in prog.cut:
        x = prog.summed(k, vals)
        st.hist[k][t % len(st.hist[k])] = x
        st.in_flight += float(np.sum(x))
    return np.asarray(vals[prog.out]).ravel()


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

    Examples
    --------
    >>> from spikenav import Model
    >>> from spikenav.formats.nir import run_nir, to_nir
    >>> run = run_nir(to_nir(Model.grid(1, 3)), source=0, goal=2)
    >>> run.first_spike.tolist(), run.goal_time  # one step per unit delay along the row
    ([0, 1, 2], 2)
    """
    nir = require_nir()
    if dt is None:
        dt = float((graph.metadata or {}).get("dt", 1.0))
    prog = _compile(graph, nir, dt, source, goal)
    stim = np.zeros(prog.n_in)
    stim[int(source)] = 1.0
    st = _State(
        hist={k: np.zeros((int(kk.max(initial=0)) + 1, kk.size)) for k, kk in prog.dly.items()},
        v={k: np.zeros(prm[0].size) for k, prm in prog.neur.items()},
        stim=stim,
        first=np.full(prog.n_out, -1, np.int64),
    )
    if steps is None:
        # Bounds every first-spike time of a fire-once network; stops networks that keep re-firing.
        steps = (prog.n_out + 1) * (1 + max((int(kk.max(initial=0)) for kk in prog.dly.values()), default=0)) + 1
    limit, t = int(steps), -1
    while t + 1 < limit:
        t += 1
        y = _step(prog, st, t)
        st.first[(y > 0) & (st.first < 0)] = t
        if goal is not None and st.first[int(goal)] >= 0:
            break
        if st.in_flight <= 0:
            break
    goal_time = int(st.first[int(goal)]) if goal is not None and st.first[int(goal)] >= 0 else t
    return NirRun(st.first, goal_time, st.spikes, st.events)
