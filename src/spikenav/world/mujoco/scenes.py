"""Deprecated: moved to :mod:`spikenav.worlds.mujoco.scenes` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

_MOVED_TO = "spikenav.worlds.mujoco.scenes"
forward(globals(), _MOVED_TO)
