"""Deprecated: moved to :mod:`spikenav.worlds.mujoco.render` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.worlds.mujoco.render"
forward(globals(), _MOVED_TO)
