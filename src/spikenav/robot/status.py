"""How a waypoint leg ends: one :class:`LegStatus` for every world, recording and live node.

The compiled kernels (:mod:`.controller`, :mod:`.replay`) return and store these values as
plain integers (:data:`KERNEL_GOING` and its siblings, taken from the enum here, once);
:class:`~enum.IntEnum` keeps them comparable to those integers. Python code compares with
the :class:`LegStatus` members.
"""

from __future__ import annotations

from enum import IntEnum


class LegStatus(IntEnum):
    """The state or end of a leg.

    * ``GOING``: still being driven (the controller's per-tick answer);
    * ``REACHED``: the estimate came within ``reach_m`` of the waypoint: learned from;
    * ``TIMED_OUT``: not reached in ``timeout_s``: the waypoint is blocked (cost 10 into it);
    * ``ABANDONED``: a new plan replaced the leg before its timeout: teaches nothing;
    * ``SENSOR_LOST``: a needed sensor fell silent (or the localisation was lost) during the
      leg: teaches nothing, reported and driven again.

    Examples
    --------
    >>> from spikenav.robot import LegStatus
    >>> LegStatus(-1), LegStatus.TIMED_OUT.label, LegStatus.ABANDONED.teaches
    (<LegStatus.TIMED_OUT: -1>, 'timeout', False)
    """

    TIMED_OUT = -1
    GOING = 0
    REACHED = 1
    ABANDONED = 2
    SENSOR_LOST = 3

    @property
    def teaches(self) -> bool:
        """Whether the leg's end is evidence about the waypoint (reached or blocked)."""
        return self in (LegStatus.REACHED, LegStatus.TIMED_OUT)

    @property
    def label(self) -> str:
        """Lower-case name for tables and JSON (``timeout`` for TIMED_OUT, as learn-bag writes)."""
        return "timeout" if self is LegStatus.TIMED_OUT else self.name.lower().replace("_", "-")


# numba types an IntEnum member as its own type, which it can neither store in a float array
# nor convert with int(): the kernels use these plain integers, each defined by the enum.
KERNEL_TIMED_OUT = int(LegStatus.TIMED_OUT)
KERNEL_GOING = int(LegStatus.GOING)
KERNEL_REACHED = int(LegStatus.REACHED)
KERNEL_ABANDONED = int(LegStatus.ABANDONED)
