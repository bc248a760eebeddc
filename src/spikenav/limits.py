"""Deprecated: moved to :mod:`spikenav.core.limits` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.core.limits"
forward(globals(), _MOVED_TO)
