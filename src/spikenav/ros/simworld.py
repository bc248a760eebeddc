"""The park behind ``spikenav ros sim``: physics and sensors one tick at a time, as messages.

The world is built exactly as ``spikenav train --seed S`` builds it (the same split of the
one seed), so the waypoints, the terrain and the world's truth are the training run's.
"""

from __future__ import annotations

import numpy as np

from ..agent import TrainConfig, _start_world
from ..layers import STANDARD_LAYERS, CostLayers
from ..model import Model
from ..world.faults import SensorFaults


class SimWorld:
    """A park world stepped by external commands (see :meth:`tick`).

    Parameters
    ----------
    name : str
        World name (``park``).
    seed : int
        The run seed, split as by ``spikenav train``.
    faults : str, optional
        A ``--faults`` spec.
    """

    def __init__(self, name: str = "park", seed: int = 0, faults: str | None = None):
        f = SensorFaults.parse(faults) if faults else SensorFaults()
        self.config = TrainConfig(world=name, seed=int(seed), faults=f.to_dict())
        self.config.validate()
        self.world, _agent_rng = _start_world(self.config)
        self.graph = self.world.graph

    def start_model(self) -> Model:
        """The untrained map of this park (what ``spikenav train`` starts from)."""
        return Model(self.graph, CostLayers(self.graph.n_edges, STANDARD_LAYERS),
                     meta={"source": "spikenav ros sim", "world": self.config.world, "seed": self.config.seed})

    @property
    def time_s(self) -> float:
        return float(self.world.sim_time_s)
