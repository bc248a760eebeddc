"""Deprecated: moved to :mod:`spikenav.paper` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.paper"
forward(globals(), _MOVED_TO)
