"""Bags from outside (spikenav.formats.bags.check): real bags written by rosbags (``train --bag``), then
damaged the way an attacker would: a recursive SQLite VIEW, huge MCAP/ROS 1 lengths, flipped
bytes, FIFOs. Each ``learn-bag`` runs in a subprocess with a timeout and must end with one line
and exit 2 (or succeed), leaving every file it did not create unchanged."""

from __future__ import annotations

import os
import random
import shutil
import sqlite3
import struct
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rosbags")

from spikenav.learning.agent import TrainConfig, train
from spikenav.runs.recording import Recording
from test_hostile_outputs import snapshot


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("bags")
    out = {}
    for fmt, name in (("ros1", "b.bag"), ("sqlite3", "b_sql"), ("mcap", "b_mcap")):
        rec = Recording(bag=root / name, bag_format=fmt)
        train(root / f"run_{fmt}", TrainConfig(trials=1, seed=3), record=rec)
        rec.close()
        out[fmt] = root / name
    out["model"] = root / "run_ros1" / "start_model.npz"
    return out


def learn(bag, model, cwd, extra=(), timeout=120):
    proc = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "learn-bag", str(bag), "--model", str(model), "-o", "m2.npz", *extra],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )
    err = proc.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) <= 1, err
    return proc.returncode, err


def recursive_view(db3: Path) -> None:
    db = sqlite3.connect(db3)
    db.execute("DROP TABLE IF EXISTS message_definitions")
    db.execute(
        "CREATE VIEW message_definitions AS WITH RECURSIVE r(n, s) AS (SELECT 1, 'x' UNION ALL "
        "SELECT n + 1, s || s FROM r) SELECT n AS id, 'a' AS topic_type, 'ros2msg' AS encoding, "
        "s AS encoded_message_definition, '' AS type_description_hash FROM r"
    )
    db.commit()
    db.close()


def huge_mcap_chunk(f: Path) -> None:
    b = bytearray(f.read_bytes())
    pos = 8
    while True:
        op, n = struct.unpack_from("<BQ", b, pos)
        if op == 0x06:
            break
        pos += 9 + n
    struct.pack_into("<Q", b, pos + 1, 2**40)
    f.write_bytes(b)


def huge_ros1_chunk(f: Path) -> None:
    b = bytearray(f.read_bytes())
    i = b.find(b"op=\x05")
    j = b.find(b"size=", i - 200)
    struct.pack_into("<I", b, j + 5, 0xFFFFFFF0)
    f.write_bytes(b)


def copy_bag(src: Path, dst: Path) -> Path:
    if src.is_dir():
        shutil.copytree(src, dst)
    else:
        shutil.copy(src, dst)
    return dst


@pytest.mark.parametrize(
    "fmt,damage,word",
    [
        ("sqlite3", lambda d: recursive_view(next(d.glob("*.db3"))), "view"),
        ("mcap", lambda d: huge_mcap_chunk(next(d.glob("*.mcap"))), "claims"),
        ("ros1", huge_ros1_chunk, "claims"),
    ],
)
def test_damaged_containers_exit_2_fast(bags, tmp_path, fmt, damage, word):
    bag = copy_bag(bags[fmt], tmp_path / bags[fmt].name)
    damage(bag)
    before = snapshot(tmp_path)
    code, err = learn(bag, bags["model"], tmp_path, timeout=60)
    assert code == 2 and word in err, err
    assert snapshot(tmp_path) == before


def test_the_undamaged_bags_still_learn(bags, tmp_path):
    for fmt in ("sqlite3", "mcap"):
        code, err = learn(bags[fmt], bags["model"], tmp_path, extra=["--table", f"{fmt}.csv", "--force"])
        assert code == 0, err


@pytest.mark.parametrize("seed", range(3))
def test_flipped_bytes_never_crash_nor_hang(bags, tmp_path, seed):
    rng = random.Random(seed)
    for fmt in ("ros1", "mcap"):
        bag = copy_bag(bags[fmt], tmp_path / f"{seed}_{bags[fmt].name}")
        f = bag if bag.is_file() else next(bag.glob("*.mcap"))
        b = bytearray(f.read_bytes())
        for _ in range(50):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        f.write_bytes(b)
        code, err = learn(bag, bags["model"], tmp_path, extra=["--table", f"{seed}{fmt}.csv"])
        assert code in (0, 2), err


def test_fifos_as_bag_and_topics_are_refused_without_opening(bags, tmp_path):
    os.mkfifo(tmp_path / "pipe.bag")
    os.mkfifo(tmp_path / "pipe.toml")
    code, err = learn(tmp_path / "pipe.bag", bags["model"], tmp_path, timeout=60)
    assert code == 2 and "FIFO" in err, err
    code, err = learn(
        bags["ros1"], bags["model"], tmp_path, extra=["--topics", str(tmp_path / "pipe.toml")], timeout=60
    )
    assert code == 2 and "FIFO" in err, err
