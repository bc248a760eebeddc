"""``data fetch`` against a server that misbehaves (http.server on 127.0.0.1, in a thread).

The registry knows every file's size and sha256; the download must stop at that size, at its
deadline, at a redirect to another host, leave no temporary file, and never touch a file that
was at the target before.
"""

from __future__ import annotations

import hashlib
import http.server
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from spikenav.cli.main import main
from spikenav.formats.authors import data

BODY = os.urandom(100_000)
ENTRY = data.Entry("network", "fixed_wgts.pkl", len(BODY), hashlib.sha256(BODY).hexdigest())
REG = data.Registry("c", (ENTRY,))


class Misbehaving(http.server.BaseHTTPRequestHandler):
    mode = "ok"
    sent = 0

    def do_GET(self):
        mode = type(self).mode
        if mode == "redirect":
            port = self.server.server_address[1]
            self.send_response(302)
            self.send_header("Location", f"http://localhost:{port}/fixed_wgts.pkl")
            self.end_headers()
            return
        self.send_response(200)
        if mode == "huge-length":
            self.send_header("Content-Length", str(10 << 30))
        elif mode == "ok":
            self.send_header("Content-Length", str(len(BODY)))
        self.end_headers()
        try:
            if mode == "ok":
                self.wfile.write(BODY)
            elif mode in ("endless", "huge-length"):
                while True:
                    self.wfile.write(b"x" * 65536)
                    type(self).sent += 65536
            elif mode == "drip":
                for b in BODY:
                    self.wfile.write(bytes([b]))
                    self.wfile.flush()
                    time.sleep(0.2)
        except (ConnectionError, OSError):
            pass

    def log_message(self, *args):
        pass


@pytest.fixture()
def server():
    Misbehaving.mode, Misbehaving.sent = "ok", 0
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Misbehaving)
    httpd.daemon_threads = True
    t = threading.Thread(target=httpd.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


def leftovers(d: Path) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*")) if d.exists() else []


def test_a_well_behaved_server_still_works(tmp_path, server):
    res = data.fetch(directory=tmp_path / "d", base_url=server, registry=REG, timeout=5)
    assert res.downloaded == ["fixed_wgts.pkl"]
    assert (tmp_path / "d" / "fixed_wgts.pkl").read_bytes() == BODY


@pytest.mark.parametrize(
    "mode,word", [("endless", "more than"), ("huge-length", "announces"), ("redirect", "another host")]
)
def test_body_bounded_by_the_registry(tmp_path, server, mode, word):
    Misbehaving.mode = mode
    with pytest.raises(data.DataError, match=word):
        data.fetch(directory=tmp_path / "d", base_url=server, registry=REG, timeout=5)
    assert leftovers(tmp_path / "d") == []
    assert Misbehaving.sent < 64 * len(BODY)  # the endless body was cut near the registered size


def test_slow_drip_ends_at_the_deadline(tmp_path, server):
    Misbehaving.mode = "drip"
    t0 = time.monotonic()
    with pytest.raises(data.DataError, match="too slow"):
        data.fetch(directory=tmp_path / "d", base_url=server, registry=REG, timeout=1, min_rate=50_000)
    assert time.monotonic() - t0 < 30  # deadline 1 + 100 000 / 50 000 = 3 s, plus one read timeout
    assert leftovers(tmp_path / "d") == []


def test_a_users_file_at_the_target_is_never_touched(tmp_path, server):
    d = tmp_path / "d"
    d.mkdir()
    (d / "fixed_wgts.pkl").write_bytes(b"my own file")
    with pytest.raises(data.DataError, match="left as it is"):
        data.fetch(directory=d, base_url=server, registry=REG, timeout=5)
    assert (d / "fixed_wgts.pkl").read_bytes() == b"my own file"


def test_hash_mismatch_keeps_nothing(tmp_path, server):
    bad = data.Registry("c", (data.Entry("network", "fixed_wgts.pkl", len(BODY), "0" * 64),))
    with pytest.raises(data.DataHashError):
        data.fetch(directory=tmp_path / "d", base_url=server, registry=bad, timeout=5)
    assert leftovers(tmp_path / "d") == []


def test_fifo_at_the_target_is_refused_without_opening_it(tmp_path, server, capsys):
    d = tmp_path / "d"
    d.mkdir()
    os.mkfifo(d / "fixed_wgts.pkl")
    with pytest.raises(data.DataError, match="not a regular file"):
        data.fetch(directory=d, base_url=server, registry=REG, timeout=5)


@pytest.mark.parametrize("value", ["inf", "nan", "1e999", "-1", "0", "9" * 400])
def test_timeout_must_be_a_bounded_number(capsys, value):
    with pytest.raises(SystemExit) as e:
        main(["data", "fetch", "--timeout", value])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_sigterm_mid_download_leaves_no_temporary(tmp_path, server):
    Misbehaving.mode = "drip"
    d = tmp_path / "d"
    script = textwrap.dedent(f"""
        from spikenav.formats.authors import data
        reg = data.Registry("c", (data.Entry("network", "fixed_wgts.pkl", {len(BODY)}, "{ENTRY.sha256}"),))
        data.fetch(directory={str(d)!r}, base_url={server!r}, registry=reg, timeout=30, min_rate=1)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not list(d.glob(".*.part")) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert list(d.glob(".*.part")), "the download never started"
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert not list(d.glob(".*.part"))
    assert not d.exists()  # the folder the fetch made is gone too
    d.mkdir()
    # a temporary a SIGKILLed fetch left is removed by the next fetch (its name is of our form)
    (d / ".fixed_wgts.pkl.abcd1234.part").write_bytes(b"x")
    (d / ".mine.part").write_bytes(b"the user's")
    Misbehaving.mode = "ok"
    data.fetch(directory=d, base_url=server, registry=REG, timeout=5)
    assert sorted(p.name for p in d.iterdir()) == [".mine.part", "fixed_wgts.pkl"]
