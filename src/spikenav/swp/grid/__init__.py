"""The SWP on raster maps: waves that find a neuron's synapses from its cell index.

A grid model (every synapse joins two 8-neighbouring cells) needs no CSR. :class:`GridQuery`
answers the event engine's calls with the same times, causes and paths
(:mod:`spikenav.swp.grid.engine`, on the layout of :func:`grid_layout`); :class:`GoalQuery` is the
goal-directed wave, A* as a first-spike wave on reduced delays (:mod:`spikenav.swp.grid.goal`).
"""

from spikenav.swp.grid.engine import GRID_ENGINE_MIN_NODES, GridQuery
from spikenav.swp.grid.goal import GoalLayout, GoalQuery, goal_layout
from spikenav.swp.grid.layout import GridLayout, grid_layout

__all__ = ["GRID_ENGINE_MIN_NODES", "GoalLayout", "GoalQuery", "GridLayout", "GridQuery", "goal_layout", "grid_layout"]
