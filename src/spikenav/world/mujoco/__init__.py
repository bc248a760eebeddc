"""Deprecated: moved to :mod:`spikenav.worlds.mujoco` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.worlds.mujoco"
forward(globals(), _MOVED_TO)
