"""The result every SWP backend returns: one wave from a start until the goal fired.

Kept apart from :mod:`spikenav.swp.backends` so that the backends (engine, reference, Brian2)
can build it without importing the dispatcher that imports them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt


@dataclass
class Wave:
    """One backend's wave from a start until the goal fired.

    Attributes
    ----------
    first_spike : int array
        First-spike step of each neuron, -1 if it did not fire by ``goal_time``.
    goal_time : int
        Step at which the goal fired.
    spikes_emitted, synaptic_events : int
        See :mod:`spikenav.swp.neurocost`.
    parent : int array or None
        Causes of the first spikes when the backend records them (the event engine), else None.
    """

    first_spike: npt.NDArray[np.int64]
    goal_time: int
    spikes_emitted: int
    synaptic_events: int
    parent: npt.NDArray[np.int64] | None = None
