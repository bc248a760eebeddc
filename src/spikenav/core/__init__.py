"""The nouns every layer shares: the waypoint graph, the cost layers, the errors and the input limits.

A :class:`WaypointGraph` holds the waypoints and their directed edges as CSR arrays;
:class:`CostLayers` hold one cost per edge and sensor and combine into the :class:`CostMap` every
planner is scored on; a :class:`Calibration` turns sensor readings into costs. Nothing here
imports another spikenav package except :mod:`spikenav._util`.
"""

from spikenav.core.errors import NoPathError, SpikenavError
from spikenav.core.graph import GraphError, WaypointGraph
from spikenav.core.layers import Calibration, CostLayers, CostMap, LayerError

__all__ = [
    "Calibration",
    "CostLayers",
    "CostMap",
    "GraphError",
    "LayerError",
    "NoPathError",
    "SpikenavError",
    "WaypointGraph",
]
