"""Path planners behind one protocol (see :mod:`spikenav.planners.base`)."""

from .base import PlanResult, Planner, PlannerError, available, make_planner, make_result, register

__all__ = ["PlanResult", "Planner", "PlannerError", "available", "make_planner", "make_result", "register"]
