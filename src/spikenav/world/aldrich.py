"""Deprecated: moved to :mod:`spikenav.worlds.aldrich.twin` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.worlds.aldrich.twin"
forward(globals(), _MOVED_TO)
