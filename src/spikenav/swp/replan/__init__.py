"""Incremental replanning on the grid engine: after delays change, only what changes fires again.

:class:`Replanner` keeps one wave's first-spike times from the robot's cell and repairs them
(:mod:`spikenav.swp.replan.engine`); with a goal the repair is goal-directed (Lifelong Planning
A*), and every answer equals a fresh wave's.
"""

from spikenav.swp.replan.engine import ReplanError, Replanner

__all__ = ["ReplanError", "Replanner"]
