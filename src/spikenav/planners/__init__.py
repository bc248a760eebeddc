"""Path planners behind one protocol: the SWP and the peers it is compared with.

Every planner is built from a :class:`~spikenav.core.graph.WaypointGraph` and a
:class:`~spikenav.core.layers.CostMap`, answers ``plan(start, goal)`` between node ids with a
:class:`PlanResult` scored on that same map, and is found by name in one registry
(:func:`make_planner`, :func:`available`): ``swp`` (the Spiking Wavefront Planner),
``dijkstra``, ``naive``, ``astar``, ``astar_admissible``, ``astar_legacy``, ``dstar_lite``,
``rrtstar`` and ``rrtstar_legacy`` (see :mod:`spikenav.planners.base`).
"""

from spikenav.planners.base import Planner, PlannerError, PlanResult, available, make_planner, make_result, register

__all__ = ["PlanResult", "Planner", "PlannerError", "available", "make_planner", "make_result", "register"]
