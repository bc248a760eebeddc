"""Deprecated: moved to :mod:`spikenav.learning.eprop` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.learning.eprop"
forward(globals(), _MOVED_TO)
