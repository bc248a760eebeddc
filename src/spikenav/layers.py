"""Deprecated: moved to :mod:`spikenav.core.layers` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.core.layers"
forward(globals(), _MOVED_TO)
