"""Deprecated: moved to :mod:`spikenav.formats.nav2` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.formats.nav2"
forward(globals(), _MOVED_TO)
