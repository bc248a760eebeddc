"""``ros run --mcap --live --keep`` against the simulator: the log lines up and the server stays."""

from __future__ import annotations

import asyncio
import concurrent.futures
import json
import re

from .conftest import wait_until
from .helpers import LOW_RATES, T_RUN, start_node, start_sim, store_rows, summary


class _Json:
    """mcap decoder factory for the JSON channels."""

    @staticmethod
    def decoder_for(encoding, schema):
        return json.loads if encoding == "json" else None


def _hello(port: int, subprotocol: str) -> str:
    import websockets

    async def go():
        async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[subprotocol], open_timeout=10) as ws:
            assert ws.subprotocol == subprotocol
            return json.loads(await asyncio.wait_for(ws.recv(), 10))["op"]

    with concurrent.futures.ThreadPoolExecutor(1) as pool:  # not in a thread where another loop may run
        return pool.submit(asyncio.run, go()).result()


def test_live_keep_serves_after_training_and_the_mcap_has_raw_channels_and_frames(master, spawn, park, tmp_path):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    start_sim(master, spawn, *LOW_RATES)
    run = tmp_path / "run"
    node = start_node(
        master,
        spawn,
        park,
        run,
        "--trials",
        "1",
        "--json",
        "--live",
        "--port",
        "0",
        "--keep",
        "--mcap",
        tmp_path / "run.mcap",
    )
    m = wait_until(
        lambda: re.search(r"stays up on ws://127.0.0.1:(\d+)", node.stderr()) or node.p.poll() is not None,
        T_RUN,
        "training to end",
    )
    assert node.p.poll() is None, node.stderr()
    port = int(m.group(1))
    assert summary(node)["trials"] == 1 and [r["trial"] for r in store_rows(run)] == [1]  # printed, saved
    for sub in ("foxglove.sdk.v1", "foxglove.websocket.v1"):
        assert _hello(port, sub) == "serverInfo"  # still serving, to both kinds of viewer
    node.stop()  # SIGINT
    assert node.p.returncode == 0, node.stderr()
    with open(tmp_path / "run.mcap", "rb") as fh:
        r = make_reader(fh, decoder_factories=[DecoderFactory(), _Json()])
        s = r.get_summary()
        chans = {c.topic: s.schemas[c.schema_id].name for c in s.channels.values()}
        msgs = [(ch.topic, dec) for _, ch, _m, dec in r.iter_decoded_messages()]
    assert chans["/scan"] == "foxglove.LaserScan" and chans["/imu"] == "spikenav.Imu"
    assert chans["/layers/current"] == "foxglove.SceneUpdate"
    frames = {d.frame_id for t, d in msgs if t == "/scan"}
    imu = [d for t, d in msgs if t == "/imu"]
    assert imu and abs(imu[-1]["linear_acceleration"]["z"] - 9.81) < 2.0
    frames |= {d["frame_id"] for d in imu}
    placed = {t.child_frame_id for top, d in msgs if top in ("/tf", "/tf_static") for t in d.transforms}
    assert frames and frames <= placed and "base_link" in placed
    assert all(e.frame_id == "map" for t, d in msgs if t.startswith("/layers/") for e in d.entities)
