"""Deprecated: moved to :mod:`spikenav.swp.event.engine` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.swp.event.engine"
forward(globals(), _MOVED_TO)
