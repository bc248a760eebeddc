"""What a prepared plan reads of the model it was built for (:class:`spikenav.model.Model` is a
layer above ``swp``, so the plans name only these members).
"""

from __future__ import annotations

from typing import Protocol, TypeAlias

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostLayers

#: A node, given as its ``(row, col)`` cell or as its id.
Where: TypeAlias = tuple[int, int] | int


class PlannedModel(Protocol):
    """A model as :class:`~spikenav.swp.event.fastplan.FastPlan` and
    :class:`~spikenav.swp.grid.goal.GoalPlan` read it: its graph, its layers and its node lookup.
    """

    graph: WaypointGraph
    layers: CostLayers

    def node(self, where: Where) -> int:
        """The node id of a ``(row, col)`` cell or of a node id."""
        ...
