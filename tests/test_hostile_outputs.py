"""Round two: one output policy for every command (spikenav._util.outpolicy).

Each case builds a user's folder, runs a real command line that must refuse before writing
(one line, exit 2), and checks by hash that no file the command did not create changed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

from spikenav import Model
from spikenav.cli.main import main


def snapshot(root: Path) -> dict[str, str]:
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        if p.is_symlink():
            out[rel] = "link:" + os.readlink(p)
        elif p.is_fifo():
            out[rel] = "fifo"
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def refused(argv, capsys, *words) -> str:
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


@pytest.fixture()
def home(tmp_path, monkeypatch) -> Path:
    monkeypatch.chdir(tmp_path)
    m = Model.grid(4, 4, 5.0)
    m.layers.values = np.random.default_rng(0).uniform(1, 10, m.layers.values.shape)
    m.save(tmp_path / "m.npz")
    (tmp_path / "drive.bag").write_bytes(b"#ROSBAG V2.0\n" + bytes(64))
    (tmp_path / "topics.toml").write_text("[topics]\n")
    (tmp_path / "cal.json").write_text("{}\n")
    return tmp_path


LEARN = ["learn-bag", "drive.bag", "--model", "m.npz", "-o", "m2.npz"]


@pytest.mark.parametrize(
    "extra,word",
    [
        (["--table", "drive.bag"], "input"),
        (["--table", "m.npz"], "input"),
        (["--mcap", "m2.npz"], "-o"),
        (["--topics", "topics.toml", "--table", "topics.toml"], "input"),
        (["--calibration", "cal.json", "--table", "cal.json"], "input"),
        (["--table", "m2.npz"], "-o"),
    ],
)
def test_learn_bag_outputs_never_alias_inputs_or_each_other(home, capsys, extra, word):
    before = snapshot(home)
    refused(LEARN + extra, capsys, word)
    assert snapshot(home) == before


def test_learn_bag_default_table_never_replaces_a_users_file(home, capsys):
    (home / "m2.legs.csv").write_text("my own table\n")
    before = snapshot(home)
    refused(LEARN, capsys, "--force", "m2.legs.csv")
    assert snapshot(home) == before


def test_hard_link_and_symlink_to_an_input_are_refused(home, capsys):
    os.link(home / "m.npz", home / "hard.npz")
    (home / "soft.npz").symlink_to(home / "m.npz")
    before = snapshot(home)
    for alias in ("hard.npz", "soft.npz"):
        refused(["show", "--model", "m.npz", "-o", alias], capsys, "input")
        refused(["export-graph", "--model", alias, "-o", "m.npz"], capsys, "input")
    assert snapshot(home) == before


def test_named_output_through_a_symlink_needs_force(home, capsys, tmp_path_factory):
    elsewhere = tmp_path_factory.mktemp("elsewhere") / "precious.svg"
    elsewhere.write_text("not ours")
    (home / "fig.svg").symlink_to(elsewhere)
    refused(["show", "--model", "m.npz", "-o", "fig.svg"], capsys, "symlink", "--force")
    assert elsewhere.read_text() == "not ours"


@pytest.mark.parametrize("target", ["model.npz", "config.json", "trials.sqlite"])
def test_view_never_writes_over_the_run_it_reads(home, capsys, target):
    run = home / "run"
    run.mkdir()
    for name in ("model.npz", "config.json", "trials.sqlite"):
        (run / name).write_bytes(name.encode())
    before = snapshot(home)
    refused(["view", "run", "-o", f"run/{target}"], capsys, "input")
    assert snapshot(home) == before


def test_view_default_page_replaces_only_its_own_page(home, capsys):
    (home / "m.html").write_text("<html>the user's page</html>")
    before = snapshot(home)
    refused(["view", "m.npz"], capsys, "--force")
    assert snapshot(home) == before
    assert main(["view", "m.npz", "--force"]) == 0
    first = (home / "m.html").read_text()
    assert main(["view", "m.npz"]) == 0  # now the page is ours: replaced without --force
    assert (home / "m.html").read_text() == first


def _write_map(home: Path, name: str, pixels: np.ndarray) -> Path:
    from PIL import Image

    Image.fromarray(pixels).save(home / f"{name}.pgm")
    (home / f"{name}.yaml").write_text(
        f"image: {name}.pgm\nresolution: 0.5\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.25\nnegate: 0\n"
    )
    return home / f"{name}.yaml"


def test_import_map_never_writes_over_the_image_or_a_masks_image(home, capsys):
    _write_map(home, "base", np.full((6, 6), 254, np.uint8))
    _write_map(home, "mask", np.full((6, 6), 254, np.uint8))
    before = snapshot(home)
    refused(["import-map", "base.yaml", "-o", "base.pgm"], capsys, "input")
    refused(["import-map", "base.yaml", "--mask", "m=mask.yaml", "-o", "mask.pgm"], capsys, "input")
    assert snapshot(home) == before


def test_export_map_pgm_beside_never_replaces_a_users_image(home, capsys):
    (home / "out.pgm").write_bytes(b"P5 the user's picture")
    before = snapshot(home)
    refused(["export-map", "--model", "m.npz", "-o", "out.yaml"], capsys, "--force")
    assert snapshot(home) == before


def test_train_into_a_users_folder_never_replaces_their_files(home, capsys):
    folder = home / "mine"
    folder.mkdir()
    (folder / "model.npz").write_bytes(b"my model")
    (folder / "truth.npz").write_bytes(b"my truth")
    before = snapshot(home)
    refused(["train", "--trials", "1", "--out", "mine"], capsys, "--force")
    assert snapshot(home) == before


@pytest.mark.parametrize(
    "extra",
    [
        ["--mcap", "run/model.npz"],
        ["--bag", "x.bag", "--mcap", "x.bag"],
        ["--bag", "run/model.npz", "--bag-format", "sqlite3"],
    ],
)
def test_train_recordings_never_alias_the_run(home, capsys, extra):
    before = snapshot(home)
    refused(["train", "--trials", "1", "--out", "run", *extra], capsys, "also")
    assert snapshot(home) == before


def test_fifo_and_directory_outputs_are_refused(home, capsys):
    os.mkfifo(home / "pipe.svg")
    (home / "dir.svg").mkdir()
    refused(["show", "--model", "m.npz", "-o", "pipe.svg"], capsys, "FIFO")
    refused(["show", "--model", "m.npz", "-o", "dir.svg"], capsys, "directory")


def test_a_254_character_output_name_is_written(home, capsys):
    name = "a" * 250 + ".svg"
    assert main(["show", "--model", "m.npz", "-o", name]) == 0, capsys.readouterr().err
    assert (home / name).read_bytes().startswith(b"<?xml")
    assert not [p for p in home.iterdir() if p.name.endswith(".tmp")]


def test_a_failed_command_leaves_the_folder_as_it_found_it(home, capsys):
    before = snapshot(home)
    # learn-bag on a junk bag fails after the policy passed: no table, no model, no new folder
    assert main(["learn-bag", "drive.bag", "--model", "m.npz", "-o", "new/deeper/m2.npz"]) == 2
    assert snapshot(home) == before


def test_viewer_json_escapes_every_angle_bracket(tmp_path):
    from spikenav.viewer import build_page, export_data

    m = Model.grid(3, 3, 1.0)
    path = tmp_path / "<!--<script>.npz"
    m.save(path)
    page = build_page(export_data(path))
    block = page.split('<script id="spikenav-data" type="application/json">', 1)[1].split("</script>", 1)[0]
    assert "<" not in block and ">" not in block
    data = json.loads(block)  # the browser's JSON.parse sees the same text
    assert "<!--<script>" in data["source"]


def test_view_serve_is_quiet_when_clients_reset(home):
    import signal
    import socket
    import struct
    import subprocess
    import sys
    import urllib.request

    proc = subprocess.Popen(
        [sys.executable, "-m", "spikenav.cli", "view", "m.npz", "-o", "page.html", "--serve", "--port", "0"],
        cwd=home,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = None
        for _ in range(5):
            line = proc.stdout.readline()
            if line.startswith("serving "):
                url = line.split()[1]
                break
        assert url, "the server never said where it serves"
        host, port = url.split("//")[1].rstrip("/").split(":")
        for partial in (b"", b"GET / HTTP/1.1\r\n", b"GET / HTTP/1.1\r\nHost: x\r\n\r\n"):
            s = socket.create_connection((host, int(port)))
            s.sendall(partial)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))  # close with RST
            s.close()
        body = urllib.request.urlopen(url, timeout=30).read()  # still serving, the same page
        assert body == (home / "page.html").read_bytes()
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    assert "Traceback" not in err and "Error" not in err, err
