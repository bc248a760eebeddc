"""Deprecated: moved to :mod:`spikenav.core.graph` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.core.graph"
forward(globals(), _MOVED_TO)
