"""Deprecated: moved to :mod:`spikenav.swp.grid.engine` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.swp.grid.engine"
forward(globals(), _MOVED_TO)
