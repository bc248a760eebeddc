"""Deprecated package: only the old import paths README.md named live here (see docs/architecture.md)."""

_MOVED_TO = None
