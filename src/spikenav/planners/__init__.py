"""Path planners behind one protocol (see :mod:`spikenav.planners.base`)."""

from spikenav.planners.base import Planner, PlannerError, PlanResult, available, make_planner, make_result, register

__all__ = ["PlanResult", "Planner", "PlannerError", "available", "make_planner", "make_result", "register"]
