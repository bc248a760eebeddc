"""Deprecated: moved to :mod:`spikenav.formats.authors.legacy` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.formats.authors.legacy"
forward(globals(), _MOVED_TO)
