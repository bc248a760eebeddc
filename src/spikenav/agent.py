"""Deprecated: moved to :mod:`spikenav.learning.agent` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.learning.agent"
forward(globals(), _MOVED_TO)
