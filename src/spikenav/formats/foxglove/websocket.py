"""The live Foxglove server for every viewer: both WebSocket subprotocols on one port.

foxglove-sdk (0.30) serves only ``foxglove.sdk.v1`` and drops a client offering
``foxglove.websocket.v1`` (Lichtblick, older Foxglove Studio builds) with 400 "Missing expected
sec-websocket-protocol header". The two speak the same messages (the SDK's is the renamed
ws-protocol v1: ``serverInfo``, ``advertise``, ``subscribe``, binary message data), so
:class:`SubprotocolBridge` listens on the user's port, accepts either subprotocol, and relays
each client frame for frame to the SDK's server on a private loopback port under
``foxglove.sdk.v1``. It runs an asyncio loop (``websockets``) in one daemon thread.
"""

from __future__ import annotations

import asyncio
import threading

from spikenav.core.errors import SpikenavError

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")


class SubprotocolBridge:
    """Serve ``host:port`` (0: any free port, see :attr:`port`) for the SDK server ``sdk``.

    Raises
    ------
    SpikenavError
        The port cannot be bound, or the ``websockets`` package is missing.
    """

    def __init__(self, sdk, host: str = "127.0.0.1", port: int = 8765):
        try:
            import websockets  # noqa: F401
        except ImportError:  # pragma: no cover - the bags extra brings it
            sdk.stop()
            raise SpikenavError("--live needs the websockets package (pip install spikenav[bags])") from None
        self.sdk = sdk
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(host, int(port)), daemon=True, name="foxglove-bridge")
        self._thread.start()
        self._ready.wait(30)
        if self._error is not None:
            sdk.stop()
            raise SpikenavError(f"cannot serve the Foxglove WebSocket on {host}:{port} ({self._error})")

    def _run(self, host: str, port: int) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._server = self._loop.run_until_complete(self._serve(host, port))
        except OSError as exc:
            self._error = exc
            self._ready.set()
            return
        self.port = self._server.sockets[0].getsockname()[1]
        self._ready.set()
        self._loop.run_forever()

    async def _serve(self, host: str, port: int):
        from websockets.asyncio.server import serve
        from websockets.typing import Subprotocol

        return await serve(
            self._client,
            host,
            port,
            subprotocols=[Subprotocol(p) for p in SUBPROTOCOLS],
            max_size=None,
            compression=None,
        )

    async def _client(self, ws) -> None:
        from websockets.asyncio.client import connect
        from websockets.exceptions import ConnectionClosed
        from websockets.typing import Subprotocol

        try:
            async with connect(
                f"ws://127.0.0.1:{self.sdk.port}",
                subprotocols=[Subprotocol(SUBPROTOCOLS[0])],
                max_size=None,
                compression=None,
            ) as sdk:

                async def pump(src, dst):
                    async for frame in src:
                        await dst.send(frame)

                tasks = [asyncio.ensure_future(pump(ws, sdk)), asyncio.ensure_future(pump(sdk, ws))]
                _done, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
                for t in pending:
                    t.cancel()
        except (ConnectionClosed, OSError):
            pass

    def stop(self) -> None:
        """Close the bridge and the SDK's server."""
        if self._loop.is_running():

            async def shutdown():
                self._server.close()
                await self._server.wait_closed()

            try:
                asyncio.run_coroutine_threadsafe(shutdown(), self._loop).result(10)
            except Exception:
                pass
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10)
        self.sdk.stop()
