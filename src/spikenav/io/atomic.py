"""Deprecated: moved to :mod:`spikenav._util.atomic` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav._util.atomic"
forward(globals(), _MOVED_TO)
