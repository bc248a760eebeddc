"""Foxglove: MCAP logs of a run and the live WebSocket server."""
