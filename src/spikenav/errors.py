"""Deprecated: moved to :mod:`spikenav.core.errors` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.core.errors"
forward(globals(), _MOVED_TO)
