"""Foxglove: MCAP logs of a run and the live WebSocket server.

:class:`FoxgloveLog` (:mod:`spikenav.formats.foxglove.log`) writes a run's GPS, poses, waypoints,
plans, spike waves and layers as Foxglove messages; :mod:`spikenav.formats.foxglove.websocket`
bridges the SDK's server to both WebSocket subprotocols. foxglove-sdk (the ``bags`` extra) is
imported when a log is opened.
"""

from spikenav.formats.foxglove.log import FoxgloveLog

__all__ = ["FoxgloveLog"]
