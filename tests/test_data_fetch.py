"""``spikenav data fetch`` against a real HTTP server on 127.0.0.1 (http.server in a thread).

Small files made here are served with a matching test registry; the command-line tests use
the package's own registry with copies of ``../shared`` files (skipped when absent) or with
files that cannot match it (tampered), a folder without them (404) and a closed port.
"""

from __future__ import annotations

import functools
import hashlib
import http.server
import socket
import threading
from pathlib import Path

import pytest
from tests.conftest import ALDRICH

from spikenav.cli.main import main
from spikenav.formats.authors import data


class _Server:
    def __init__(self, root: Path):
        self.requests: list[str] = []
        log = self.requests

        class Handler(http.server.SimpleHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_GET(self):
                log.append(self.path)
                super().do_GET()

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=str(root)))
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def served(tmp_path):
    root = tmp_path / "www"
    root.mkdir()
    srv = _Server(root)
    yield root, srv
    srv.close()


def _make(root: Path, files: dict[str, bytes]) -> data.Registry:
    entries = []
    for path, content in files.items():
        p = root / path
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(content)
        entries.append(data.Entry(data.group_of(path), path, len(content), hashlib.sha256(content).hexdigest()))
    return data.Registry("testcommit", tuple(entries))


FILES = {
    "fixed_wgts.pkl": b"network" * 1000,
    "adaptive/trial1.txt": b"[(0, 0)]\n",
    "pathanalysis/paths/RRT_0-0_1-1.txt": b"route\n",
    "wps/wp_1.pkl": b"w" * 5000,
}


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_registry_groups_match_the_manifest_rule():
    reg = data.load_registry()
    assert reg.commit == "9d3864fce35894088b2b0d58209cab8888e0b4e6"
    by = {g: [e for e in reg.entries if e.group == g] for g in data.GROUPS}
    assert len(by["routes"]) == 75 and len(by["checkpoints"]) == 350
    assert {e.path for e in by["network"]} == {"fixed_wgts.pkl", "chkpt.pkl"}
    assert all("/" not in e.path.removeprefix("pathanalysis/paths/") for e in by["routes"])
    assert all(e.path.startswith("pathanalysis/") and e.path.endswith("_pths.pkl") for e in by["paths"])
    assert all(len(e.sha256) == 64 and e.size > 0 for e in reg.entries)


def test_registry_equals_the_release_manifest():
    manifest = ALDRICH / "MANIFEST.tsv"
    if not manifest.is_file():
        pytest.skip("../shared not present: MANIFEST.tsv of the authors' release is needed")
    assert data.registry_from_manifest(manifest) == data.load_registry()


def test_complete_then_resumed_fetch(tmp_path, served):
    root, srv = served
    reg = _make(root, FILES)
    got = []
    res = data.fetch(directory=tmp_path / "d", base_url=srv.url, registry=reg, advance=got.append)
    assert sorted(res.downloaded) == sorted(FILES) and res.present == []
    for path, content in FILES.items():
        assert (tmp_path / "d" / path).read_bytes() == content
    assert sum(got) == sum(len(c) for c in FILES.values())
    n = len(srv.requests)
    # a second run downloads nothing
    res2 = data.fetch(directory=tmp_path / "d", base_url=srv.url, registry=reg)
    assert res2.downloaded == [] and sorted(res2.present) == sorted(FILES) and len(srv.requests) == n
    # resumed after a partial fetch: only the missing file is downloaded
    (tmp_path / "d" / "wps/wp_1.pkl").unlink()
    res3 = data.fetch(directory=tmp_path / "d", base_url=srv.url, registry=reg)
    assert res3.downloaded == ["wps/wp_1.pkl"] and srv.requests[n:] == ["/wps/wp_1.pkl"]
    # a file that is not the registered one is never replaced nor deleted: refused, left as it was
    (tmp_path / "d" / "fixed_wgts.pkl").write_bytes(b"half")
    with pytest.raises(data.DataError, match="left as it is"):
        data.fetch(directory=tmp_path / "d", base_url=srv.url, registry=reg)
    assert (tmp_path / "d" / "fixed_wgts.pkl").read_bytes() == b"half"


def test_only_groups(tmp_path, served):
    root, srv = served
    reg = _make(root, FILES)
    res = data.fetch(["routes", "adaptive"], directory=tmp_path / "d", base_url=srv.url, registry=reg)
    assert sorted(res.downloaded) == ["adaptive/trial1.txt", "pathanalysis/paths/RRT_0-0_1-1.txt"]
    assert not (tmp_path / "d" / "fixed_wgts.pkl").exists()
    with pytest.raises(data.DataError, match="unknown data group"):
        data.fetch(["nope"], directory=tmp_path / "d", base_url=srv.url, registry=reg)


def test_tampered_file_is_not_kept_and_named(tmp_path, served):
    root, srv = served
    reg = _make(root, FILES)
    (root / "wps/wp_1.pkl").write_bytes(b"x" * 5000)  # same size, other bytes
    with pytest.raises(data.DataHashError, match="wps/wp_1.pkl"):
        data.fetch(directory=tmp_path / "d", base_url=srv.url, registry=reg)
    assert not (tmp_path / "d" / "wps/wp_1.pkl").exists()
    wps = tmp_path / "d" / "wps"
    assert not wps.exists() or not list(wps.iterdir())  # no temporary left behind (the folder it made: removed)


def test_missing_file_404(tmp_path, served):
    root, srv = served
    reg = _make(root, FILES)
    (root / "adaptive/trial1.txt").unlink()
    with pytest.raises(data.DataError, match=r"adaptive/trial1.txt: HTTP 404"):
        data.fetch(directory=tmp_path / "d", base_url=srv.url, registry=reg)
    assert not (tmp_path / "d" / "adaptive/trial1.txt").exists()


def test_server_down(tmp_path):
    reg = data.Registry("c", (data.Entry("network", "fixed_wgts.pkl", 3, "0" * 64),))
    with pytest.raises(data.DataUnreachableError):
        data.fetch(directory=tmp_path / "d", base_url=f"http://127.0.0.1:{_closed_port()}", registry=reg, timeout=3)


# ------------------------------------------------------------------ the command
def test_cli_fetch_network_from_shared_copies(tmp_path, served, capsys, monkeypatch):
    root, srv = served
    for name in ("fixed_wgts.pkl", "chkpt.pkl"):
        src = ALDRICH / name
        if not src.is_file():
            pytest.skip("../shared not present: the released network files are needed to serve them")
        (root / name).write_bytes(src.read_bytes())
    d = tmp_path / "cache"
    assert main(["data", "fetch", "--only", "network", "--dir", str(d), "--base-url", srv.url]) == 0
    out = capsys.readouterr().out
    assert "2 downloaded" in out and (d / "fixed_wgts.pkl").read_bytes() == (ALDRICH / "fixed_wgts.pkl").read_bytes()
    assert main(["data", "fetch", "--only", "network", "--dir", str(d), "--base-url", srv.url + "/"]) == 0
    assert "0 downloaded" in capsys.readouterr().out
    # the commands read the fetched copy first
    monkeypatch.setenv("SPIKENAV_DATA", str(d))
    loc = data.locate("network")
    assert loc.source == "fetched" and loc.path == d / "fixed_wgts.pkl"
    assert main(["data", "status", "--json"]) == 0
    assert '"fetched"' in capsys.readouterr().out


def test_cli_tampered_exit_2_names_file(tmp_path, served, capsys):
    root, srv = served
    (root / "fixed_wgts.pkl").write_bytes(b"not the network")
    (root / "chkpt.pkl").write_bytes(b"not the network")
    d = tmp_path / "cache"
    assert main(["data", "fetch", "--only", "network", "--dir", str(d), "--base-url", srv.url]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "registry" in err and ("chkpt.pkl" in err or "fixed_wgts.pkl" in err)
    assert not any(p.is_file() for p in d.rglob("*"))


def test_cli_404_and_server_down(tmp_path, served, capsys):
    root, srv = served
    assert main(["data", "fetch", "--only", "network", "--dir", str(tmp_path / "c"), "--base-url", srv.url]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "404" in err
    url = f"http://127.0.0.1:{_closed_port()}"
    assert main(["data", "fetch", "--dir", str(tmp_path / "c"), "--base-url", url, "--timeout", "3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "could not be fetched" in err and "spikenav data fetch" in err
    assert "Traceback" not in err


def test_cli_bad_group(capsys):
    with pytest.raises(SystemExit) as e:
        main(["data", "fetch", "--only", "network,bogus"])
    assert e.value.code == 2 and capsys.readouterr().err.count("\n") == 1


def test_demo_gives_up_quickly_without_a_server(tmp_path, monkeypatch):
    """A server that accepts the connection and never answers: the demo's fetch times out and says
    in one line what it leaves out (it never hangs)."""
    from spikenav.cli.demo import fetch_if_missing

    monkeypatch.setenv("SPIKENAV_DATA", str(tmp_path / "cache"))
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(8)  # never accepted, never answered
    try:
        note = fetch_if_missing(1.0, quiet=True, base_url=f"http://127.0.0.1:{silent.getsockname()[1]}")
    finally:
        silent.close()
    assert note is not None and "\n" not in note and "left out" in note and "spikenav data fetch" in note
    note = fetch_if_missing(1.0, quiet=True, base_url=f"http://127.0.0.1:{_closed_port()}")
    assert note is not None and "could not be fetched" in note


def test_reproduce_without_paths_uses_located_data(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SPIKENAV_DATA", str(tmp_path / "empty"))
    monkeypatch.setenv("SPIKENAV_SHARED", str(tmp_path / "noshared"))
    assert main(["reproduce", "table2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "spikenav data fetch" in err
