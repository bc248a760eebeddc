"""The neuromorphic cost of one plan: spikes emitted and synaptic events delivered.

On a chip, energy and time go into spikes (a neuron firing) and synaptic events (a spike
delivered through one synapse to its target). Every SWP backend (the event engine, the
time-stepped reference, Brian2, a NIR-imported network) reports both numbers for a plan, with
this definition:

* The counted network is the *fire-once* SWP: each neuron fires at most once per plan (its
  first spike) and stays refractory until the plan ends (Eq. 2 with ``beta`` below any
  input the plan can bring). The plan's output depends only on first spikes, and with the
  paper's ``beta = -10`` re-firings on echoes never change a first-spike time (see
  :mod:`spikenav.swp.dynamics`); a chip implements the planner as this network and resets it
  between plans, so echoes are not part of the planner's cost.
* The wave starts at step 0 with the start neuron's spike and stops at the end of step
  ``T``, the step in which the goal first fires (``T = 0`` when start = goal).
* ``spikes_emitted``: spikes fired in steps ``0..T``, i.e. the neurons whose first spike is at
  most ``T`` (every neuron firing together with the goal included).
* ``synaptic_events``: spikes *arriving* at a synapse's target in steps ``1..T``. A spike fired
  at step ``t`` across a synapse of delay ``D`` arrives at ``t + D``; arrivals at targets that
  already fired count too (the synapse still delivers them). Spikes still in flight after ``T``
  do not count.

:func:`wavefront_counts` computes both from first-spike times (used by the event engine, which
does not simulate arrivals one by one); the other backends count them while simulating, and the
tests check that they agree.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt


def wavefront_counts(
    edge_src: npt.NDArray[np.integer[Any]],
    delays: npt.NDArray[np.integer[Any]],
    first_spike: npt.NDArray[np.integer[Any]],
    goal_time: int,
) -> tuple[int, int]:
    """``(spikes_emitted, synaptic_events)`` of a fire-once wave stopped after step ``goal_time``.

    Parameters
    ----------
    edge_src : int array, per edge
        Source neuron of each synapse.
    delays : int array, per edge
        Synaptic delays (steps, >= 1).
    first_spike : int array, per neuron
        First-spike step of each neuron, -1 if it did not fire.
    goal_time : int
        Last simulated step ``T`` (the goal's first-spike step).

    Returns
    -------
    spikes_emitted : int
        Neurons with ``0 <= first_spike <= T``.
    synaptic_events : int
        Synapses whose source fired at ``t`` with ``t + D <= T``.
    """
    first_spike = np.asarray(first_spike, np.int64)
    T = int(goal_time)
    fired = (first_spike >= 0) & (first_spike <= T)
    t_src = first_spike[np.asarray(edge_src, np.int64)]
    arrive = t_src + np.asarray(delays, np.int64)
    events = (t_src >= 0) & (t_src <= T) & (arrive <= T)
    return int(fired.sum()), int(events.sum())
