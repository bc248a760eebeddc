"""Starting ``spikenav ros sim`` and ``ros run`` against a test's master, and reading what they left."""

from __future__ import annotations

import json
import sqlite3
import xmlrpc.client
from pathlib import Path

from .conftest import wait_until

#: Lower message rates for tests that are not about rates (one message per stream per tick).
LOW_RATES = ["--rates", "imu=1,feedback=1,odometry=1"]
T_RUN = 180  # wall seconds any node run in these tests may take at most


def published(master, topic: str) -> bool:
    proxy = xmlrpc.client.ServerProxy(master.uri)
    try:
        code, _m, topics = proxy.getPublishedTopics("/test", "")
    except OSError:
        return False
    return code == 1 and any(t == topic for t, _ty in topics)


def start_sim(master, spawn, *args, name="sim"):
    """``spikenav ros sim`` on the test's master; returns once it publishes /clock."""
    p = spawn(["ros", "sim", "--seed", "0", *args], master.env(), name)
    wait_until(lambda: published(master, "/clock") or p.p.poll() is not None, 120, "the simulator's /clock")
    assert p.p.poll() is None, p.stderr()
    return p


def start_node(master, spawn, park, out: Path, *args, name="node"):
    return spawn(
        ["ros", "run", "--model", park["model"], "--out", out, "--calibration", park["config"], "--wait", "20", *args],
        master.env(),
        name,
    )


def store_rows(run: Path) -> list[dict]:
    db = sqlite3.connect(str(run / "trials.sqlite"))
    try:
        cols = [c[1] for c in db.execute("PRAGMA table_info(trials)")]
        return [dict(zip(cols, r)) for r in db.execute("SELECT * FROM trials ORDER BY trial")]
    finally:
        db.close()


def store_visits(run: Path) -> list[dict]:
    db = sqlite3.connect(str(run / "trials.sqlite"))
    try:
        cols = [c[1] for c in db.execute("PRAGMA table_info(visits)")]
        return [dict(zip(cols, r)) for r in db.execute("SELECT * FROM visits ORDER BY trial, seq")]
    finally:
        db.close()


def integrity(run: Path) -> str:
    db = sqlite3.connect(str(run / "trials.sqlite"))
    try:
        return db.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        db.close()


def summary(proc) -> dict:
    return json.loads(proc.stdout())
