"""Deprecated: moved to :mod:`spikenav._util.outpolicy` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav._util.outpolicy"
forward(globals(), _MOVED_TO)
