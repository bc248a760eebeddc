"""Deprecated: moved to :mod:`spikenav.worlds` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.worlds"
forward(globals(), _MOVED_TO)
