"""Reference SWP dynamics: Eqs. (1)-(4) of the paper, stepped literally, vectorised with numpy.

State per neuron ``i``: membrane ``v_i``, recovery ``u_i`` and input ``I_i``; per synapse
``j -> i`` a countdown ``d_ij``. At each step ``t -> t+1``:

* every running countdown decreases by one; a synapse whose countdown reaches 0 delivers
  one unit of input to its target (Eq. 3);
* ``v_i(t+1) = u_i(t) + I_i(t+1)`` (Eq. 1); the neuron fires when ``v_i >= 1``;
* ``u_i(t+1) = beta`` if it fired, else ``min(u_i(t) + 1, 0)`` (Eq. 2);
* a neuron that fires (re)starts the countdown of each outgoing synapse at ``D`` (Eq. 4).

Timing convention. A spike fired at step ``t`` across a synapse of delay ``D`` arrives at
step ``t + D``, as the paper's text says ("a spike signal takes D time steps before being
received"). Eqs. (3)-(4) read literally (countdown set at ``t+1``, input counted one step
after it reaches 1) would add one extra step per hop, i.e. use ``D + 1``; we follow the text,
so first-spike times equal least total delays (checked against Dijkstra in the tests).

When a neuron fires twice. After a spike ``u = beta`` and recovers by 1 per step, so at
``k`` steps after its spike the neuron needs ``1 - min(beta + k - 1, 0)`` coincident inputs to
fire again. A spike echoed back by a neighbour arrives after a round trip ``D_ij + D_ji``; when
the round trip is longer than ``|beta|`` (with ``beta = -10``: ``D_ij + D_ji >= 11``) one echo
re-fires the neuron, and the pair keeps oscillating. Re-firings never reach a neuron that has
not fired yet (a neuron's first spike already reached all its neighbours), so they change no
first-spike time. The spike table records every spike; the readouts and the eligibility traces
use each neuron's *first* spike, the wavefront the paper describes.

One spike per synapse. Eq. (4) read literally *restarts* a running countdown when its
neuron fires again, which would cancel the spike in flight. That can happen: a neuron
re-fired by echoes (after a round trip longer than ``|beta|``, or sooner by several
coincident echoes, since ``k`` steps after a spike ``12 - k`` inputs suffice with
``beta = -10``) while one of its synapses with a longer delay is still counting would delay,
or with a running oscillation forever postpone, its neighbour's first spike. The paper's
premise is that ``beta`` keeps visited neurons from being reactivated, so the wavefront is
what the model means: here a synapse that is still counting keeps its spike and ignores
the new one. Only re-fire spikes are ever ignored, and a re-fire spike can never be a
neuron's first input (the first spike of the same neuron crossed the same synapse earlier),
so first-spike times are exactly the least total delays for any delays (tested against
Dijkstra, the event engine and Brian2, including delays above ``|beta|``).

Termination. The wave stops at the end of the step in which the goal fires. If no spike is in
flight toward a neuron that has not fired yet and the goal has not fired, no later step can
change that: :class:`~spikenav.core.errors.NoPathError` is raised at once (the released code loops
forever in this case).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit

from spikenav.core.errors import NoPathError
from spikenav.swp._types import I64Array

DEFAULT_BETA = -10


@dataclass
class SpikeTable:
    """Result of a time-stepped run.

    Attributes
    ----------
    times, neurons : int arrays
        Every spike, in firing order (by time, then neuron id within a step).
    first_spike : int array
        First-spike time of each neuron, -1 if it did not fire.
    goal_time : int
        Step at which the goal fired (or the last simulated step of a full run).
    synaptic_events : int
        Spikes that arrived at a synapse's target (Eq. 3 deliveries) in steps ``1..goal_time``
        (see :mod:`spikenav.swp.neurocost`).
    """

    times: npt.NDArray[np.int64]
    neurons: npt.NDArray[np.int64]
    first_spike: npt.NDArray[np.int64]
    goal_time: int
    synaptic_events: int = 0

    @property
    def n_spikes(self) -> int:
        """Number of spikes in the table."""
        return len(self.times)


def simulate(
    indptr: npt.ArrayLike,
    indices: npt.ArrayLike,
    delays: npt.ArrayLike,
    source: int,
    goal: int | None = None,
    beta: int = DEFAULT_BETA,
    max_steps: int | None = None,
) -> SpikeTable:
    """Step Eqs. (1)-(4) from a spike at ``source`` until ``goal`` fires.

    Parameters
    ----------
    indptr, indices : CSR adjacency (edge ``e`` goes ``src(e) -> indices[e]``).
    delays : int array, one axonal delay ``D >= 1`` per edge.
    source : neuron whose ``v`` is set to 1 at step 0.
    goal : neuron whose first spike ends the run; ``None`` runs until every reachable
        neuron has fired once (re-firings may continue, but cannot reach anyone new).
    beta : recovery value after a spike (Eq. 2), negative.
    max_steps : optional safety bound on steps.

    Returns
    -------
    SpikeTable

    Raises
    ------
    NoPathError
        If ``goal`` can never fire.
    """
    net = _Network(indptr, indices, delays, source, goal, beta)
    t = 0
    ids = np.array([source], dtype=np.int64)  # step 0: the start neuron is driven to v = 1
    while True:
        net.fire(ids, t)
        if goal is not None and net.first[goal] >= 0:
            break
        if not net.can_reach_new():
            if goal is not None:
                raise NoPathError(f"no spike can reach neuron {goal} from neuron {source}")
            break
        if max_steps is not None and t >= max_steps:
            raise NoPathError(f"goal did not fire within {max_steps} steps")
        t += 1
        ids = net.step()
    return SpikeTable(np.concatenate(net.times), np.concatenate(net.neurons), net.first, t, net.events)


class _Network:
    """The state of Eqs. (1)-(4) on one network, updated in place step by step.

    Every array is preallocated: each step is the same whole-array update, done in place (no
    per-step allocation except the spike records).
    """

    def __init__(
        self,
        indptr: npt.ArrayLike,
        indices: npt.ArrayLike,
        delays: npt.ArrayLike,
        source: int,
        goal: int | None,
        beta: int,
    ) -> None:
        self.indptr = np.asarray(indptr, dtype=np.int64)
        self.indices = np.asarray(indices, dtype=np.int64)
        self.delays = np.asarray(delays, dtype=np.int64)
        n = len(self.indptr) - 1
        m = len(self.indices)
        if len(self.delays) != m:
            raise ValueError(f"one delay per edge expected ({m}), got {len(self.delays)}")
        if m and self.delays.min() < 1:
            raise ValueError("SWP delays are integers >= 1")
        if beta >= 0:
            raise ValueError("beta must be negative")
        if not (0 <= source < n) or (goal is not None and not (0 <= goal < n)):
            raise ValueError("source/goal out of range")
        self.n = n
        self.beta = int(beta)
        self.src_of_edge = np.repeat(np.arange(n), np.diff(self.indptr))
        self.countdown = np.zeros(m, dtype=np.int64)  # d_ij per synapse
        self.first = np.full(n, -1, dtype=np.int64)
        self.times: list[npt.NDArray[np.int64]] = []
        self.neurons: list[npt.NDArray[np.int64]] = []
        self.in_flight = np.empty(m, dtype=bool)
        self.arrived = np.empty(m, dtype=bool)
        self.scratch = np.empty(m, dtype=bool)
        self.restart = np.empty(m, dtype=bool)
        # toward_new[e]: the target of synapse e has not fired yet (first[indices] < 0), kept up to
        # date as neurons first fire instead of being recomputed every step.
        self.unfired = np.ones(n, dtype=bool)
        self.toward_new = np.ones(m, dtype=bool)
        self.v = np.empty(n, dtype=np.int64)
        self.fired = np.zeros(n, dtype=bool)
        self.fired[source] = True
        self.u = np.zeros(n, dtype=np.int64)  # u(-1) = 0 everywhere
        self.u[source] = self.beta  # Eq. 2 at t = 0
        self.events = 0

    def fire(self, ids: npt.NDArray[np.int64], t: int) -> None:
        """Record the spikes of neurons ``ids`` at step ``t`` and start their synapses (Eq. 4)."""
        if not ids.size:
            return
        self.times.append(np.full(ids.size, t, dtype=np.int64))
        self.neurons.append(ids)
        new = ids[self.unfired[ids]]
        if new.size:
            self.first[new] = t
            self.unfired[new] = False
            np.take(self.unfired, self.indices, out=self.toward_new)
        # Eq. 4: a spike starts the countdown of each outgoing synapse; a synapse still
        # carrying a spike keeps it (see "One spike per synapse" in the module docstring).
        np.take(self.fired, self.src_of_edge, out=self.restart)
        np.logical_and(self.restart, self.countdown == 0, out=self.restart)
        np.copyto(self.countdown, self.delays, where=self.restart)

    def can_reach_new(self) -> bool:
        """Whether a spike is in flight toward a neuron that never fired (only such a spike can
        change the outcome); also marks the synapses in flight for :meth:`step`.
        """
        np.greater(self.countdown, 0, out=self.in_flight)
        np.logical_and(self.in_flight, self.toward_new, out=self.scratch)
        return bool(self.scratch.any())

    def step(self) -> npt.NDArray[np.int64]:
        """One step of Eqs. (1)-(3); returns the neurons that fire in it."""
        in_flight, arrived, u = self.in_flight, self.arrived, self.u
        np.subtract(self.countdown, in_flight, out=self.countdown)
        np.equal(self.countdown, 0, out=arrived)
        np.logical_and(arrived, in_flight, out=arrived)
        self.events += int(np.count_nonzero(arrived))
        current = np.bincount(self.indices[arrived], minlength=self.n)  # Eq. 3: I_i(t)
        np.add(u, current, out=self.v)  # Eq. 1: v_i(t) = u_i(t-1) + I_i(t)
        np.greater_equal(self.v, 1, out=self.fired)
        np.add(u, 1, out=u)  # Eq. 2: u_i(t) = beta if fired, else min(u_i(t-1) + 1, 0)
        np.minimum(u, 0, out=u)
        np.copyto(u, self.beta, where=self.fired)
        return np.flatnonzero(self.fired)


@njit(cache=True)
def _count_refires(
    indptr: I64Array, indices: I64Array, delays: I64Array, source: int, goal_time: int, beta: int
) -> tuple[int, int]:
    n = indptr.shape[0] - 1
    m = indices.shape[0]
    R = 1
    for e in range(m):
        if delays[e] + 1 > R:
            R = delays[e] + 1
    head = np.full(R, -1, np.int64)
    nxt = np.full(m, -1, np.int64)
    busy = np.zeros(m, np.bool_)
    last = np.full(n, -1, np.int64)  # step of the latest spike (-1: never fired)
    inp = np.zeros(n, np.int64)
    touched = np.empty(n, np.int64)
    fired = np.empty(n, np.int64)
    first = 1
    refires = 0
    last[source] = 0
    for e in range(indptr[source], indptr[source + 1]):
        busy[e] = True
        b = delays[e] % R
        nxt[e] = head[b]
        head[b] = e
    for t in range(1, goal_time + 1):
        b = t % R
        e = head[b]
        head[b] = -1
        nt = 0
        while e >= 0:  # Eq. 3: deliveries at step t
            f = nxt[e]
            busy[e] = False
            j = indices[e]
            if inp[j] == 0:
                touched[nt] = j
                nt += 1
            inp[j] += 1
            e = f
        nf = 0
        for a in range(nt):  # Eq. 1-2: v = u(t-1) + I(t); u recovers by 1 per step up to 0
            j = touched[a]
            u = 0 if last[j] < 0 else min(beta + (t - 1 - last[j]), 0)
            if u + inp[j] >= 1:
                if last[j] < 0:
                    first += 1
                else:
                    refires += 1
                last[j] = t
                fired[nf] = j
                nf += 1
            inp[j] = 0
        for a in range(nf):  # Eq. 4, one spike per synapse: a synapse still in flight keeps its spike
            j = fired[a]
            for e2 in range(indptr[j], indptr[j + 1]):
                if not busy[e2]:
                    busy[e2] = True
                    b2 = (t + delays[e2]) % R
                    nxt[e2] = head[b2]
                    head[b2] = e2
    return first, refires


def count_refires(
    indptr: npt.ArrayLike,
    indices: npt.ArrayLike,
    delays: npt.ArrayLike,
    source: int,
    goal_time: int,
    beta: int = DEFAULT_BETA,
) -> tuple[int, int]:
    """``(first_spikes, refires)`` of Eqs. (1)-(4) with ``beta`` in steps ``0..goal_time``.

    An event-driven count of the same dynamics :func:`simulate` steps (same timing, recovery
    and one-spike-per-synapse rules): ``first_spikes`` neurons fire for the first time and
    ``refires`` spikes are neurons firing again (echoes), up to the end of step ``goal_time``.
    The fire-once backends (event engine, Brian2, a NIR run) report their re-fires with it;
    the tests check it against :func:`simulate`'s spike table.
    """
    if beta >= 0:
        raise ValueError("beta must be negative")
    first, refires = _count_refires(
        np.ascontiguousarray(indptr, np.int64),
        np.ascontiguousarray(indices, np.int64),
        np.ascontiguousarray(delays, np.int64),
        int(source),
        int(goal_time),
        int(beta),
    )
    return int(first), int(refires)
