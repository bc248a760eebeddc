"""Deprecated: moved to :mod:`spikenav.formats.foxglove.log` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.formats.foxglove.log"
forward(globals(), _MOVED_TO)
