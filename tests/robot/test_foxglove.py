"""Foxglove: the MCAP log of a run read back with the mcap reader (channels, schemas, counts, time
order, contents against the run), and the live WebSocket server answering a Foxglove handshake."""

import os
import socket

import numpy as np
import pytest

pytest.importorskip("foxglove")
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from spikenav.cli.main import main
from spikenav.formats.foxglove.log import FoxgloveLog
from spikenav.learning.agent import TrainConfig, train
from spikenav.model import load
from spikenav.runs.recording import Recording

TOPICS = {
    "/robot/gps": "foxglove.LocationFix",
    "/robot/pose": "foxglove.PoseInFrame",
    "/tf": "foxglove.FrameTransforms",
    "/tf_static": "foxglove.FrameTransforms",
    "/waypoints": "foxglove.SceneUpdate",
    "/plan/spike_wave": "foxglove.SceneUpdate",
    "/plan/path": "foxglove.PosesInFrame",
    "/drive/path": "foxglove.PosesInFrame",
    **{f"/layers/{k}": "foxglove.SceneUpdate" for k in ("current", "obstacle", "slope", "blocked")},
}


def _read(path):
    with open(path, "rb") as fh:
        r = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = r.get_summary()
        chans = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        counts = {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()}
        msgs = [(ch.topic, m.log_time, dec) for _, ch, m, dec in r.iter_decoded_messages(log_time_order=False)]
    return chans, counts, msgs


def test_train_mcap_matches_the_run(tmp_path):
    import sqlite3

    trials = 4
    rec = Recording(mcap=tmp_path / "run.mcap", bag=tmp_path / "run.bag")
    train(tmp_path / "run", TrainConfig(trials=trials, seed=5), record=rec)
    chans, counts, msgs = _read(tmp_path / "run.mcap")
    assert chans == TOPICS
    for topic in ("/plan/path", "/plan/spike_wave", "/drive/path"):
        assert counts[topic] == trials
    assert all(counts[f"/layers/{k}"] == trials + 1 for k in ("current", "obstacle", "slope", "blocked"))
    assert counts["/waypoints"] == 1 and counts["/robot/pose"] == counts["/tf"] == counts["/robot/gps"] > trials
    # time order: every channel's log times never go back, and they cover the bag's span
    last = {}
    for topic, t, _ in msgs:
        assert t >= last.get(topic, 0), topic
        last[topic] = t
    # contents against the run: the planned and driven paths of the trial store, the final layers
    db = sqlite3.connect(tmp_path / "run" / "trials.sqlite")
    rows = db.execute("SELECT planned_path, driven_path FROM trials ORDER BY trial").fetchall()
    model = load(tmp_path / "run" / "model.npz")
    g = model.graph
    import json

    plans = [m for tp, _, m in msgs if tp == "/plan/path"]
    drives = [m for tp, _, m in msgs if tp == "/drive/path"]
    for (planned, driven), p, d in zip(rows, plans, drives):
        for cells, msg in ((json.loads(planned), p), (json.loads(driven), d)):
            xy = np.array([[q.position.x, q.position.y] for q in msg.poses])
            np.testing.assert_allclose(xy, g.xy[[g.node(tuple(c)) for c in cells]])
    # the spike wave of the first plan: one sphere per neuron that fired, labelled with its first-spike time
    start = load(tmp_path / "run" / "start_model.npz")
    first = json.loads(rows[0][0])
    res = start.plan(tuple(first[0]), tuple(first[-1]))
    wave = next(m for tp, _, m in msgs if tp == "/plan/spike_wave").entities[0]
    fired = np.flatnonzero(res.first_spike >= 0)
    assert len(wave.spheres) == len(fired)
    assert sorted(int(t.text) for t in wave.texts) == sorted(int(v) for v in res.first_spike[fired])
    # the last layers: in frame map, one line per directed edge along it (on its right), the
    # final model's delays in the metadata, red for high costs
    ent = [m for tp, _, m in msgs if tp == "/layers/current"][-1].entities[0]
    assert ent.frame_id == "map" and len(ent.lines) == 1
    vals = np.array([float(v) for v in ent.metadata[0].value.split(",")])
    np.testing.assert_allclose(vals, model.layers["current"], rtol=1e-5)
    pts = np.array([[p.x, p.y] for p in ent.lines[0].points]).reshape(-1, 2, 2)
    assert len(pts) == g.n_edges
    mid, edge_mid = pts.mean(axis=1), (g.xy[g.edge_src] + g.xy[g.edge_dst]) / 2
    assert np.all(np.hypot(*(mid - edge_mid).T) < 0.35)  # along the real (rotated) edge, just beside it
    d_line, d_edge = pts[:, 1] - pts[:, 0], g.xy[g.edge_dst] - g.xy[g.edge_src]
    cos = np.sum(d_line * d_edge, axis=1) / np.hypot(*d_line.T) / np.hypot(*d_edge.T)
    assert np.all(cos > 0.999)  # pointing the edge's way
    red = np.array([c.r for c in ent.lines[0].colors])[::2]
    assert red[np.argmax(vals)] >= red[np.argmin(vals)]
    # every frame named is placed: base_link by /tf, the sensor frames by /tf_static
    static = {t.child_frame_id for tp, _, m in msgs if tp == "/tf_static" for t in m.transforms}
    assert {"imu_link", "front_laser", "gps"} <= static
    # pose samples come from the robot's estimate at 2 Hz: no more than the run's seconds * 2 + trials
    span_s = (max(t for _, t, _ in msgs) - min(t for _, t, _ in msgs)) / 1e9
    assert counts["/robot/pose"] <= 2 * span_s + trials + 2


def test_learn_bag_mcap(tmp_path, capsys):
    train(tmp_path / "run", TrainConfig(trials=3, seed=2), record=Recording(bag=tmp_path / "d.bag"))
    code = main(
        [
            "learn-bag",
            str(tmp_path / "d.bag"),
            "--model",
            str(tmp_path / "run" / "start_model.npz"),
            "-o",
            str(tmp_path / "m2.npz"),
            "--mcap",
            str(tmp_path / "lb.mcap"),
        ]
    )
    assert code == 0, capsys.readouterr().err
    chans, counts, _ = _read(tmp_path / "lb.mcap")
    assert chans == TOPICS and counts["/plan/path"] == 3 and counts["/layers/blocked"] == 3


def test_a_failed_run_leaves_no_mcap(tmp_path, capsys):
    code = main(
        [
            "train",
            "--trials",
            "2",
            "--seed",
            "1",
            "--out",
            str(tmp_path / "r"),
            "--mcap",
            str(tmp_path / "x.mcap"),
            "--faults",
            "gps_dropout=7",
        ]
    )
    assert code == 2 and not (tmp_path / "x.mcap").exists()
    assert [p for p in os.listdir(tmp_path) if p.endswith(".tmp")] == []


@pytest.mark.parametrize("subprotocol", ["foxglove.sdk.v1", "foxglove.websocket.v1"])
def test_live_server_speaks_both_foxglove_subprotocols(subprotocol):
    """A client offering either subprotocol (Foxglove's SDK one, or Lichtblick's and older
    Studio's) gets serverInfo and the advertised channels, subscribes to a layer and receives
    its message data, logged while it is connected."""
    import asyncio
    import concurrent.futures
    import json
    import struct
    import time

    import websockets

    from spikenav.core.layers import STANDARD_LAYERS, CostLayers
    from spikenav.worlds import make_world

    g = make_world("park", seed=0).graph
    log = FoxgloveLog(g, live=True, port=0)

    async def session():
        async with websockets.connect(
            f"ws://127.0.0.1:{log.port}", subprotocols=[subprotocol], open_timeout=10, max_size=None
        ) as ws:
            assert ws.subprotocol == subprotocol
            info = json.loads(await asyncio.wait_for(ws.recv(), 10))
            adv = json.loads(await asyncio.wait_for(ws.recv(), 10))
            assert info["op"] == "serverInfo" and adv["op"] == "advertise"
            chans = {c["topic"]: c for c in adv["channels"]}
            assert chans["/layers/current"]["schemaName"] == "foxglove.SceneUpdate"
            await ws.send(
                json.dumps(
                    {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": chans["/layers/current"]["id"]}]}
                )
            )
            await asyncio.sleep(0.5)
            log.layers(123_456_789, CostLayers(g.n_edges, STANDARD_LAYERS))
            while True:
                frame = await asyncio.wait_for(ws.recv(), 10)
                if isinstance(frame, bytes) and frame[0] == 1:  # message data
                    return struct.unpack_from("<IQ", frame, 1)

    try:
        # in a thread of its own: a session-scoped Playwright (the browser tests) keeps an event loop
        # running in the main thread, where asyncio.run refuses to start another
        with concurrent.futures.ThreadPoolExecutor(1) as pool:
            assert pool.submit(asyncio.run, session()).result() == (7, 123_456_789)
    finally:
        log.close()
    # the server stops with the log
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", log.port), timeout=1).close()
        except OSError:
            break
        time.sleep(0.2)
    else:
        pytest.fail("the live server still accepts connections after close()")
