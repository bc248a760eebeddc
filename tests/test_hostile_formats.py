"""Crafted files of every format: one line and exit 2, bounded memory, nothing written.

Model files (zip members, .npy headers, meta.json, array consistency), run folders
(config.json, truth.npz, checkpoints, trials.sqlite), sweep SPECs and sweep stores. Each case
runs the real CLI in a child process under ``RLIMIT_AS`` and reads its peak RSS from
``os.wait4``: a small file may not cost gigabytes.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import sqlite3
import struct
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

from fuzz_server import ForkServer
from spikenav import Model
from spikenav.formats.modelfile import dumps

MB = 1 << 20
#: Peak RSS a refused input may add to a forked child (over the modules already imported).
RSS_LIMIT = 250 * MB
_SERVER = None


def run_limited(argv, cwd):
    """Run ``spikenav ARGV`` in a forked child under RLIMIT_AS (``tests/fuzz_server.py``):
    (exit code, stderr, peak RSS over the server's own)."""
    global _SERVER
    if _SERVER is None:
        _SERVER = ForkServer(3 << 30, 120)
    r = _SERVER.run(argv, cwd)
    return r["code"], r["stderr"], r["rss"]


@pytest.fixture(scope="module", autouse=True)
def _close_server():
    yield
    global _SERVER
    if _SERVER is not None:
        _SERVER.close()
        _SERVER = None


def snapshot(root: Path) -> dict:
    return {
        str(p.relative_to(root)): (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir")
        for p in sorted(root.rglob("*"))
    }


# ---------------------------------------------------------------------- crafting model files
def members(raw: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def rezip(parts: dict[str, bytes], method=zipfile.ZIP_DEFLATED) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=method) as zf:
        for name, data in parts.items():
            zf.writestr(name, data)
    return out.getvalue()


def patch(
    raw: bytes, name: str, *, flags: int | None = None, method: int | None = None, size: int | None = None
) -> bytes:
    """Rewrite a member's flag bits, method or declared size in both of its zip headers."""
    buf = bytearray(raw)
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        info = zf.getinfo(name)
        start_dir = zf.start_dir
    local = info.header_offset
    pos = start_dir
    while buf[pos : pos + 4] == b"PK\x01\x02":
        n, e, c = struct.unpack_from("<HHH", buf, pos + 28)
        if buf[pos + 46 : pos + 46 + n].decode() == name:
            central = pos
            break
        pos += 46 + n + e + c
    for base, off_flag, off_method, off_size in ((local, 6, 8, 22), (central, 8, 10, 24)):
        if flags is not None:
            struct.pack_into("<H", buf, base + off_flag, flags)
        if method is not None:
            struct.pack_into("<H", buf, base + off_method, method)
        if size is not None:
            struct.pack_into("<I", buf, base + off_size, size)
    return bytes(buf)


def npy(arr) -> bytes:
    b = io.BytesIO()
    np.lib.format.write_array(b, np.asarray(arr), allow_pickle=False)
    return b.getvalue()


def npy_header(shape, descr="<f8", pad=0) -> bytes:
    """A .npy header declaring ``shape`` (no data after it)."""
    header = repr({"descr": descr, "fortran_order": False, "shape": tuple(shape)}) + " " * pad
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    return (
        b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode()
        if len(header) < 65536
        else b"\x93NUMPY\x02\x00" + struct.pack("<I", len(header)) + header.encode()
    )


def deflated_zeros(n: int) -> bytes:
    """A zip with one member ``junk.npy`` of ``n`` zero bytes, compressed in chunks (a zip bomb)."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    chunk = b"\0" * MB
    # After a full flush the compressor starts afresh, so every 1 MB block deflates to the same bytes.
    block = c.compress(chunk) + c.flush(zlib.Z_FULL_FLUSH)
    body = block * (n // MB) + c.flush()
    crc = 0
    for _ in range(n // MB):
        crc = zlib.crc32(chunk, crc)
    name = b"junk.npy"
    local = struct.pack("<4sHHHHHIIIHH", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, len(body), n, len(name), 0) + name
    central = (
        struct.pack(
            "<4sHHHHHHIIIHHHHHII", b"PK\x01\x02", 20, 20, 0, 8, 0, 0x21, crc, len(body), n, len(name), 0, 0, 0, 0, 0, 0
        )
        + name
    )
    return local + body, central


def with_bomb(raw: bytes, n: int) -> bytes:
    """``raw`` (a model zip) plus an unused member of ``n`` zero bytes, deflated."""
    parts = members(raw)
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for k, v in parts.items():
            zf.writestr(k, v)
    base = out.getvalue()
    with zipfile.ZipFile(io.BytesIO(base)) as zf:
        start, entries = zf.start_dir, len(zf.infolist())
    local, central = deflated_zeros(n)
    central = bytearray(central)
    struct.pack_into("<I", central, 42, start)  # the bomb's local header sits where the directory was
    cd = base[start : base.index(b"PK\x05\x06")]
    eocd = struct.pack(
        "<4sHHHHIIH", b"PK\x05\x06", 0, 0, entries + 1, entries + 1, len(cd) + len(central), start + len(local), 0
    )
    return base[:start] + local + cd + bytes(central) + eocd


@pytest.fixture(scope="module")
def good() -> tuple[Model, bytes]:
    m = Model.grid(5, 5, 5.0, origin=(33.6, -117.8))
    m.layers.values = np.random.default_rng(2).uniform(1, 10, m.layers.values.shape)
    return m, dumps(m)


_CACHE: dict = {}


def model_cases(good) -> dict[str, bytes]:
    if "cases" not in _CACHE:
        _CACHE["cases"] = _model_cases(good)
    return _CACHE["cases"]


def _model_cases(good) -> dict[str, bytes]:
    m, raw = good
    parts = members(raw)
    meta = json.loads(parts["meta.json"])
    n, e = m.graph.n_nodes, m.graph.n_edges

    def with_meta(**kw):
        return rezip({**parts, "meta.json": json.dumps({**meta, **kw}).encode()})

    def with_member(name, data):
        return rezip({**parts, name: data})

    rowcol = m.graph.rowcol.copy()
    dup = rowcol.copy()
    dup[1] = dup[0]
    return {
        "shape-16000": with_meta(shape=[16000, 16000]),
        "shape-negative": with_meta(shape=[-5, 5]),
        "shape-missing": rezip(
            {**parts, "meta.json": json.dumps({k: v for k, v in meta.items() if k != "shape"}).encode()}
        ),
        "shape-strings": with_meta(shape=["5", "5"]),
        "shape-three": with_meta(shape=[5, 5, 5]),
        "shape-float": with_meta(shape=[5.5, 5]),
        "shape-huge-int": with_meta(shape=[10**30, 1]),
        "origin-short": with_meta(origin=[33.6]),
        "origin-nan": rezip({**parts, "meta.json": json.dumps({**meta, "origin": [float("nan"), 1.0]}).encode()}),
        "origin-string": with_meta(origin="here"),
        "origin-out-of-range": with_meta(origin=[123.0, 500.0]),
        "meta-not-object": with_meta(meta=[1, 2]),
        "layers-not-list": with_meta(layers="current"),
        "layers-3000": with_meta(layers=[f"l{i}" for i in range(3000)]),
        "layers-3000-rows": with_member("layers.npy", npy(np.ones((3000, e)))),
        "meta-deep": rezip({**parts, "meta.json": b"[" * 100_000 + b"]" * 100_000}),
        "meta-deep-object": rezip(
            {
                **parts,
                "meta.json": json.dumps({**meta, "meta": {}}).encode()[:-2]
                + b'"x": '
                + b'{"a":' * 50_000
                + b"1"
                + b"}" * 50_001
                + b"}",
            }
        ),
        "meta-huge-declared": patch(raw, "meta.json", size=1_500_000_000),
        "meta-1.5GB-of-spaces": rezip({**parts, "meta.json": parts["meta.json"][:-1] + b" " * (40 * MB) + b"}"}),
        "member-encrypted": patch(raw, "layers.npy", flags=0x1),
        "member-deflate64": patch(raw, "layers.npy", method=9),
        "member-bzip2": patch(raw, "rowcol.npy", method=12),
        "member-unknown-method": patch(raw, "xy.npy", method=99),
        "npy-huge-header": with_member("layers.npy", npy_header((4, e), pad=200_000)),
        "npy-declares-16000x16000": with_member("layers.npy", npy_header((16000, 16000))),
        "npy-declares-more-than-it-holds": with_member("layers.npy", npy_header((4, e)) + b"\0" * 16),
        "npy-object-dtype": with_member("layers.npy", npy_header((4, e), descr="|O")),
        "npy-structured": with_member("layers.npy", npy_header((4, e), descr=[("a", "<f8")])),
        "npy-string-dtype": with_member("rowcol.npy", npy(np.array([["a", "b"]] * n))),
        "npy-bad-magic": with_member("layers.npy", b"\x93NUMPZ" + npy(np.ones((4, e)))[6:]),
        "npy-header-garbage": with_member("layers.npy", b"\x93NUMPY\x01\x00\x10\x00{'descr': __imp\n"),
        "rowcol-nan": with_member("rowcol.npy", npy(np.where(rowcol == 0, np.nan, rowcol.astype(float)))),
        "rowcol-float": with_member("rowcol.npy", npy(rowcol.astype(float) + 0.5)),
        "rowcol-negative": with_member("rowcol.npy", npy(rowcol - 3)),
        "rowcol-outside": with_member("rowcol.npy", npy(rowcol + 100)),
        "rowcol-huge": with_member("rowcol.npy", npy(np.full_like(rowcol, 2**62))),
        "rowcol-duplicate": with_member("rowcol.npy", npy(dup)),
        "rowcol-1d": with_member("rowcol.npy", npy(rowcol.ravel())),
        "xy-nan": with_member("xy.npy", npy(np.full((n, 2), np.nan))),
        "xy-short": with_member("xy.npy", npy(np.zeros((n - 1, 2)))),
        "latlon-short": with_member("latlon.npy", npy(np.zeros((3, 2)))),
        "latlon-nan": with_member("latlon.npy", npy(np.full((n, 2), np.nan))),
        "latlon-out-of-range": with_member("latlon.npy", npy(np.full((n, 2), 1000.0))),
        "indptr-2d": with_member("indptr.npy", npy(m.graph.indptr.reshape(1, -1))),
        "indptr-decreasing": with_member("indptr.npy", npy(m.graph.indptr[::-1].copy())),
        "indptr-short": with_member("indptr.npy", npy(m.graph.indptr[:-3])),
        "indptr-huge": with_member("indptr.npy", npy(np.full(n + 1, 2**62))),
        "indices-out-of-range": with_member("indices.npy", npy(m.graph.indices + n)),
        "indices-negative": with_member("indices.npy", npy(-m.graph.indices - 1)),
        "indices-self-loop": with_member("indices.npy", npy(np.repeat(np.arange(n), np.diff(m.graph.indptr)))),
        "layers-nan": with_member("layers.npy", npy(np.full((4, e), np.nan))),
        "layers-wrong-shape": with_member("layers.npy", npy(np.ones((4, e - 1)))),
        "no-waypoints": with_member("rowcol.npy", npy(np.zeros((0, 2), np.int64))),
        "member-missing": rezip({k: v for k, v in parts.items() if k != "indices.npy"}),
        "meta-missing": rezip({k: v for k, v in parts.items() if k != "meta.json"}),
        "many-members": rezip({**parts, **{f"m{i}.npy": b"" for i in range(5000)}}),
        "not-a-zip": b"PK\x03\x04 not really",
        "empty-file": b"",
    }


#: Crafted model files that are valid (one node, zero edges): they load and plan as well as they can.
def model_valid(good) -> dict[str, bytes]:
    if "valid" in _CACHE:
        return _CACHE["valid"]
    one = Model.grid(1, 1, 5.0)
    _CACHE["valid"] = {
        "one-node-zero-edges": dumps(one),
        "extra-unknown-member": rezip({**members(good[1]), "notes.txt": b"hi"}),
        # An unused member that would inflate to 2 GB: never decompressed, since only the model's members are read.
        "unused-2GB-member": with_bomb(good[1], 2048 * MB),
    }
    return _CACHE["valid"]


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory, good):
    d = tmp_path_factory.mktemp("crafted_models")
    for name, data in {**model_cases(good), **model_valid(good)}.items():
        (d / f"{name}.npz").write_bytes(data)
    return d


MODEL_COMMANDS = [
    ["plan", "--start", "0,0", "--goal", "2,2", "--model"],
    ["export-nir", "-o", "out.nir", "--model"],
]


def listing(root: Path) -> dict:
    """Names, sizes and modification times (cheap: the folder holds a 40 MB case)."""
    return {p.name: (p.stat().st_size, p.stat().st_mtime_ns) for p in sorted(root.iterdir())}


def test_crafted_model_files(model_dir, good):
    names = sorted(model_cases(good))
    failures = []
    for k, name in enumerate(names):
        # Every case through plan; every fifth through export-nir as well (the same loader).
        for cmd in MODEL_COMMANDS if k % 5 == 0 else MODEL_COMMANDS[:1]:
            before = listing(model_dir)
            size = (model_dir / f"{name}.npz").stat().st_size
            code, err, rss = run_limited([*cmd, f"{name}.npz"], cwd=model_dir)
            ok = code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
            if not ok or rss > RSS_LIMIT + 20 * size or listing(model_dir) != before:
                failures.append(f"{name} {cmd[0]}: exit {code}, rss {rss / MB:.0f} MB, stderr {err.strip()[:300]!r}")
    assert not failures, "\n".join(failures)


def test_crafted_valid_model_files(model_dir, good):
    for name in model_valid(good):
        code, err, _ = run_limited(["plan", "--start", "0,0", "--goal", "0,1", "--model", f"{name}.npz"], cwd=model_dir)
        assert code in (0, 2) and "Traceback" not in err and len(err.strip().splitlines()) <= 1, (name, err)
    for name in ("extra-unknown-member", "unused-2GB-member"):
        code, err, rss = run_limited(
            ["plan", "--start", "0,0", "--goal", "2,2", "--model", f"{name}.npz"], cwd=model_dir
        )
        assert code == 0, err
        assert rss < RSS_LIMIT, f"{name}: {rss / MB:.0f} MB"


# ---------------------------------------------------------------------- run folders
@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("runs")
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "train", "--out", str(d / "run"), "--trials", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    return d / "run"


def _sql(path: Path, *statements):
    db = sqlite3.connect(path)
    with db:
        for s in statements:
            db.execute(s)
    db.close()


def _config(run: Path, **changes):
    cfg = json.loads((run / "config.json").read_text())
    for k, v in changes.items():
        if k == "calibration":
            cfg["calibration"] = v
        else:
            cfg["config"][k] = v
    (run / "config.json").write_text(json.dumps(cfg))


def _checkpoint(run: Path, edit):
    path = sorted((run / "checkpoints").glob("trial_*.npz"))[-1]
    parts = members(path.read_bytes())
    meta = json.loads(parts["meta.json"])
    edit(meta["meta"])
    path.write_bytes(rezip({**parts, "meta.json": json.dumps(meta).encode()}))


RUN_CASES = {
    "config-trials-string": lambda r: _config(r, trials="many"),
    "config-seed-float": lambda r: _config(r, seed=1.5),
    "config-world-number": lambda r: _config(r, world=3),
    "config-unknown-key": lambda r: _config(r, colour="red"),
    "config-tau-nan": lambda r: (r / "config.json").write_text(
        (r / "config.json").read_text().replace('"tau": 25.0', '"tau": NaN')
    ),
    "config-faults-list": lambda r: _config(r, faults=[1]),
    "config-overrides-list": lambda r: _config(r, world_overrides=[1]),
    "config-calibration-garbage": lambda r: _config(r, calibration={"current": {"mean": "x"}}),
    "config-calibration-list": lambda r: _config(r, calibration=[1, 2]),
    "config-deep": lambda r: (r / "config.json").write_text("[" * 100_000 + "]" * 100_000),
    "config-not-json": lambda r: (r / "config.json").write_text("{nope"),
    "config-a-directory": lambda r: ((r / "config.json").unlink(), (r / "config.json").mkdir()),
    "truth-garbage": lambda r: (r / "truth.npz").write_bytes(b"garbage"),
    "truth-missing": lambda r: (r / "truth.npz").unlink(),
    "truth-wrong-length": lambda r: (r / "truth.npz").write_bytes(rezip({"current.npy": npy(np.ones(3))})),
    "truth-object": lambda r: (r / "truth.npz").write_bytes(rezip({"current.npy": npy_header((3,), descr="|O")})),
    "checkpoint-no-state": lambda r: _checkpoint(r, lambda m: m.pop("checkpoint")),
    "checkpoint-state-not-dict": lambda r: _checkpoint(r, lambda m: m.update(checkpoint=[1])),
    "checkpoint-rng-garbage": lambda r: _checkpoint(r, lambda m: m["checkpoint"].update(agent_rng={"state": 1})),
    "checkpoint-rng-other-generator": lambda r: _checkpoint(
        r, lambda m: m["checkpoint"]["agent_rng"].update(bit_generator="MT19937")
    ),
    "checkpoint-rng-bad-state": lambda r: _checkpoint(
        r, lambda m: m["checkpoint"]["agent_rng"].update(state={"state": "x", "inc": -1})
    ),
    "checkpoint-world-garbage": lambda r: _checkpoint(r, lambda m: m["checkpoint"].update(world={"robot": "x"})),
    "checkpoint-world-missing": lambda r: _checkpoint(r, lambda m: m["checkpoint"].pop("world")),
    "checkpoint-garbage-bytes": lambda r: sorted((r / "checkpoints").glob("*.npz"))[-1].write_bytes(b"garbage"),
    "store-null-timed-out": lambda r: _sql(r / "trials.sqlite", "UPDATE trials SET timed_out = NULL"),
    "store-text-sim-seconds": lambda r: _sql(r / "trials.sqlite", "UPDATE trials SET sim_seconds = 'soon'"),
    "store-text-mse": lambda r: _sql(r / "trials.sqlite", "UPDATE trials SET mse_truth = 'bad'"),
    "store-bad-faults-json": lambda r: _sql(r / "trials.sqlite", "UPDATE trials SET faults = '{nope'"),
    "store-faults-not-counts": lambda r: _sql(r / "trials.sqlite", 'UPDATE trials SET faults = \'{"a": "b"}\''),
    "store-bad-path-json": lambda r: _sql(r / "trials.sqlite", "UPDATE trials SET planned_path = '[[1'"),
    "store-other-format": lambda r: _sql(r / "trials.sqlite", "UPDATE meta SET value = 'other' WHERE key = 'format'"),
    "store-newer-version": lambda r: _sql(r / "trials.sqlite", "UPDATE meta SET value = '99' WHERE key = 'version'"),
    "store-bad-meta-json": lambda r: _sql(r / "trials.sqlite", "UPDATE meta SET value = '{' WHERE key = 'config'"),
    "store-no-trials-table": lambda r: _sql(r / "trials.sqlite", "DROP TABLE trials"),
    "store-a-fifo": lambda r: ((r / "trials.sqlite").unlink(), os.mkfifo(r / "trials.sqlite")),
    "lock-a-fifo": lambda r: ((r / ".lock").unlink(), os.mkfifo(r / ".lock")),
    "lock-a-directory": lambda r: ((r / ".lock").unlink(), (r / ".lock").mkdir()),
    "config-a-fifo": lambda r: ((r / "config.json").unlink(), os.mkfifo(r / "config.json")),
    "truth-a-fifo": lambda r: ((r / "truth.npz").unlink(), os.mkfifo(r / "truth.npz")),
    "store-garbage": lambda r: (r / "trials.sqlite").write_bytes(b"SQLite format 3\x00" + b"\x01" * 3000),
}


@pytest.mark.parametrize("name", sorted(RUN_CASES))
def test_crafted_run_folders(finished_run, tmp_path, name):
    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    RUN_CASES[name](run)
    before = snapshot(run)
    meta_before = None
    if (run / "trials.sqlite").is_file():
        try:
            meta_before = sqlite3.connect(run / "trials.sqlite").execute("SELECT * FROM meta ORDER BY key").fetchall()
        except sqlite3.Error:
            pass
    code, err, rss = run_limited(["train", "--out", run, "--resume", "--trials", "3"], cwd=tmp_path)
    assert code == 2, f"exit {code}: {err}"
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert rss < RSS_LIMIT, f"{rss / MB:.0f} MB"
    after = snapshot(run)
    assert after == before, "a failed resume changed the run"  # the store's meta table included
    if meta_before is not None:
        assert (
            sqlite3.connect(run / "trials.sqlite").execute("SELECT * FROM meta ORDER BY key").fetchall() == meta_before
        )


def test_nan_in_the_store_reads_back_and_resume_works(finished_run, tmp_path):
    """A NaN robot reading (a broken sensor) is stored so that resume and report still work."""
    from spikenav.runs.trialstore import TrialStore

    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    with TrialStore(run / "trials.sqlite") as st:
        rec = {k: v for k, v in st.trials()[-1].items() if k != "trial"}
        rec.update(mse_truth=float("nan"), sim_seconds=float("inf"), normalized_cost=float("-inf"))
        visits = st.visits(2)
        for v in visits:
            v["current_mean_A"] = float("nan")
        st.add_trial(2, rec, [{k: v[k] for k in v if k not in ("trial", "seq")} for v in visits])
    with TrialStore(run / "trials.sqlite") as st:
        t = st.trials()[-1]
        assert np.isnan(t["mse_truth"]) and t["sim_seconds"] == np.inf and t["normalized_cost"] == -np.inf
        assert all(np.isnan(v["current_mean_A"]) for v in st.visits(2))
        assert st.get_meta("version") == 3
    code, err, _ = run_limited(["train", "--out", run, "--resume", "--trials", "3", "--json"], cwd=tmp_path)
    assert code == 0, err


def test_version_2_store_with_null_reads_as_nan(tmp_path):
    from spikenav.runs.trialstore import TrialStore

    path = tmp_path / "trials.sqlite"
    with TrialStore(path) as st:
        st.add_trial(
            1,
            {
                "start": 0,
                "goal": 3,
                "planned_path": [[0, 0]],
                "driven_path": [[0, 0]],
                "timed_out": 0,
                "timeout_node": None,
                "delay_cost": 3,
                "normalized_cost": 3.0,
                "spikes": 5,
                "sim_seconds": 1.0,
                "sim_time_s": 1.0,
                "mse_truth": 1.0,
                "faults": {},
            },
            [],
        )
    _sql(path, "UPDATE trials SET mse_truth = NULL", "UPDATE meta SET value = '2' WHERE key = 'version'")
    with TrialStore(path) as st:
        assert np.isnan(st.summary()["mse_truth_last"]) and st.get_meta("version") == 2


# ---------------------------------------------------------------------- sweep specs and stores
SPEC_OK = '[sweep]\nexperiments = ["table2"]\ntrials = [2]\nseed = [0]\n'
SPEC_CASES = {
    "toml-deep-arrays": '[sweep]\nexperiments = ["table2"]\nseed = ' + "[" * 100_000 + "]" * 100_000 + "\n",
    "toml-deep-inline-tables": "[sweep]\nx = " + "{a = " * 50_000 + "1" + "}" * 50_000 + "\n",
    "toml-deep-dotted-key": "[sweep]\n" + ".".join(["a"] * 50_000) + " = 1\n",
    "cells-10^7": '[sweep]\nexperiments = ["table2"]\n'
    + "".join(
        f"{axis} = [{', '.join(str(v) for v in vals)}]\n"
        for axis, vals in (
            ("seed", range(100)),
            ("trials", range(1, 101)),
            ("delay_resolution", range(1, 11)),
            ("tau", [float(i) for i in range(1, 11)]),
            ("delta", [0.1 * i for i in range(1, 11)]),
        )
    ),
    "axis-10^6-values": '[sweep]\nexperiments = ["table2"]\nseed = ['
    + ",".join(str(i) for i in range(200_000))
    + "]\n",
    "spec-too-big": SPEC_OK + "# " + "x" * (2 * MB) + "\n",
    "spec-binary": "\x00\x01\x02",
}


@pytest.mark.parametrize("name", sorted(SPEC_CASES))
def test_crafted_sweep_specs(tmp_path, name):
    (tmp_path / "spec.toml").write_text(SPEC_CASES[name])
    code, err, rss = run_limited(["sweep", "spec.toml", "--scheduler", "serial", "--out", "sw"], cwd=tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, (code, err[-500:])
    assert rss < RSS_LIMIT, f"{rss / MB:.0f} MB"
    assert not (tmp_path / "sw").exists()


def test_sweep_out_checked_before_the_spec(tmp_path):
    (tmp_path / "spec.toml").write_text(SPEC_CASES["cells-10^7"])
    (tmp_path / "a_file").write_text("x")
    code, err, rss = run_limited(["sweep", "spec.toml", "--scheduler", "serial", "--out", "a_file"], cwd=tmp_path)
    assert code == 2 and "a_file" in err and "cells" not in err, err


def test_sweep_store_with_bad_json(tmp_path):
    from spikenav.sweep.store import SweepStore

    d = tmp_path / "sw"
    d.mkdir()
    (d / "spec.toml").write_text(SPEC_OK)
    with SweepStore(d / "results.sqlite") as st:
        st.add_cell('{"seed":0,"trials":2}', 0, {"seed": 0, "trials": 2}, {"table2": {}}, 1, 1.0, "w")
    _sql(d / "results.sqlite", "UPDATE cells SET results = '{not json'")
    before = snapshot(d)
    code, err, _ = run_limited(["report", d, "-o", tmp_path / "rep"], cwd=tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "results" in err
    code, err, _ = run_limited(
        ["sweep", d / "spec.toml", "--scheduler", "serial", "--out", d, "--resume"], cwd=tmp_path
    )
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert snapshot(d) == before  # the reader (report) did not write into the store
