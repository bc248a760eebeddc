"""Deprecated: moved to :mod:`spikenav._util.outpath` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav._util.outpath"
forward(globals(), _MOVED_TO)
