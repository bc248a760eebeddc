"""Crafted network pickles: none may run code, fabricate an object, segfault, or allocate much.

The unpickler (:func:`spikenav.formats.authors.legacy.safe_load_pickle`) never calls :mod:`pickle`; these
cases throw at it what a hostile file could: numpy dtypes with a forged ``__setstate__``
(the segfault of issue 19), scalars of foreign dtypes or wrong byte counts, ``bytearray(4e9)``,
object-building opcodes, allocation amplifiers, and schema violations. Each runs the real
``spikenav import-legacy`` in a child process, so a segfault is a failed assertion (exit -11),
not a dead pytest; the child's address space is capped with ``RLIMIT_AS`` and its peak RSS
read from ``os.wait4``.
"""

from __future__ import annotations

import os
import pickle
import struct
from pathlib import Path

import numpy as np
import pytest

from fuzz_server import ForkServer
from spikenav.core.errors import LegacyFormatError
from spikenav.formats.authors.legacy import safe_load_pickle

ALDRICH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "aldrich"
MB = 1 << 20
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


class Reduce:
    """An object pickled as ``func(*args)`` with optional BUILD ``state`` (crafts any REDUCE)."""

    def __init__(self, func, args, state=None):
        self.func, self.args, self.state = func, args, state

    def __reduce__(self):
        return (self.func, self.args) if self.state is None else (self.func, self.args, self.state)


def _scalar():
    from numpy._core.multiarray import scalar

    return scalar


def network(cells=None, points=None, map_size=(3, 3), n_layers=6):
    """A small valid network in the authors' format, or one with parts replaced."""
    if points is None:
        points = {}
        for k in range(4):
            rc = (k // 2, k % 2)
            points[k], points[rc] = rc, k
    if cells is None:
        cells = []
        for k in range(4):
            nbs = {j: [float(j + 1)] * n_layers for j in range(4) if j != k}
            cells.append([k, (33.6 + 1e-5 * k, -117.8 - 1e-5 * k), nbs, [], 1])
    return [list(map_size), n_layers, points, cells]


def P(*ops: bytes) -> bytes:
    """A raw protocol-4 pickle from opcode bytes."""
    return b"\x80\x04" + b"".join(ops) + b"."


def U(s: str) -> bytes:
    b = s.encode()
    return b"\x8c" + bytes([len(b)]) + b


SCALAR_G = U("numpy._core.multiarray") + U("scalar") + b"\x93"
DTYPE_G = U("numpy") + U("dtype") + b"\x93"

# The segfault of issue 19: a dtype whose forged state declares an object field, then a scalar
# of that dtype over 8 attacker bytes (numpy would read them as a PyObject pointer).
OBJ_FIELD_STATE = (3, "|", None, ("f0",), {"f0": (np.dtype("O"), 0)}, 8, 8, 0x3F)
SEGFAULT = pickle.dumps(
    Reduce(_scalar(), (Reduce(np.dtype, ("V8", False, True), OBJ_FIELD_STATE), b"A" * 8)), protocol=4
)
SEGFAULT_F8 = pickle.dumps(
    Reduce(_scalar(), (Reduce(np.dtype, ("f8", False, True), OBJ_FIELD_STATE), b"A" * 8)), protocol=4
)

CRAFTED = {
    "segfault-objfield-V8": SEGFAULT,
    "segfault-objfield-on-f8": SEGFAULT_F8,
    "forged-state-on-f8": pickle.dumps(
        Reduce(
            _scalar(),
            (Reduce(np.dtype, ("f8", False, True), (3, "<", None, ("f0",), {"f0": (1, 0)}, 8, 8, 0x3F)), b"A" * 8),
        ),
        protocol=4,
    ),
    "dtype-object": pickle.dumps(Reduce(_scalar(), (np.dtype("O"), b"A" * 8)), protocol=4),
    "dtype-structured": pickle.dumps(Reduce(_scalar(), (np.dtype([("a", "O")]), b"A" * 8)), protocol=4),
    "dtype-unicode": pickle.dumps(Reduce(_scalar(), (np.dtype("U2"), b"A" * 8)), protocol=4),
    "dtype-big-endian": pickle.dumps(Reduce(_scalar(), (np.dtype(">f8"), b"A" * 8)), protocol=4),
    "scalar-short-bytes": pickle.dumps(Reduce(_scalar(), (np.dtype("f8"), b"A" * 3)), protocol=4),
    "scalar-long-bytes": pickle.dumps(Reduce(_scalar(), (np.dtype("f8"), b"A" * 4096)), protocol=4),
    "scalar-of-list": pickle.dumps(Reduce(_scalar(), ([1], b"A" * 8)), protocol=4),
    "scalar-three-args": pickle.dumps(Reduce(_scalar(), (np.dtype("f8"), b"A" * 8, 1)), protocol=4),
    "dtype-left-in-data": pickle.dumps([np.dtype("f8")], protocol=4),
    "global-left-in-data": P(b"]", SCALAR_G, b"a"),
    "dtype-forged-build-raw": P(
        SCALAR_G,
        DTYPE_G,
        U("f8"),
        b"\x89\x88\x87R",
        b"K\x03",
        U("<"),
        b"NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00t",
        b"\x94b",
        b"h\x00",
        b"(K\x03",
        U("|"),
        b"NNNK\x08K\x08K\x3ftb",
        b"C\x08" + b"A" * 8,
        b"\x86R",
    ),
    "build-on-list": P(b"](K\x01tb"),
    "bytearray-4e9": P(
        U("builtins"), U("bytearray"), b"\x93", b"\x8a\x05" + (4 * 10**9).to_bytes(5, "little"), b"\x85R"
    ),
    "bytearray8-opcode": P(b"\x96" + struct.pack("<Q", 8) + b"A" * 8),
    "bytes8-huge-length": P(b"\x8e" + struct.pack("<Q", 2**62) + b"A" * 8),
    "unicode8-huge-length": P(b"\x8d" + struct.pack("<Q", 2**62) + b"A" * 8),
    "long4-huge-length": P(b"\x8b" + struct.pack("<i", 2**31 - 1) + b"A" * 8),
    "os-system": pickle.dumps(Reduce(os.system, ("true",)), protocol=4),
    "eval": pickle.dumps(Reduce(eval, ("1",)), protocol=2),
    "getattr-chain": pickle.dumps(Reduce(getattr, (Reduce(__import__, ("os",)), "system")), protocol=4),
    "numpy-frombuffer": pickle.dumps(Reduce(np.frombuffer, (b"A" * 8,)), protocol=4),
    "np-array": pickle.dumps(np.arange(3), protocol=4),
    "inst-opcode": b"(i__main__\nX\n.",
    "obj-opcode": b"(cbuiltins\nlist\no.",
    "newobj": P(U("builtins"), U("list"), b"\x93)\x81"),
    "persid": b"Pfoo\n.",
    "binpersid": P(U("x"), b"Q"),
    "ext1": P(b"\x82\x01"),
    "next-buffer": b"\x80\x05\x97.",
    "reduce-on-int": P(b"K\x01)R"),
    "appends-on-int": P(b"K\x01(K\x02e"),
    "setitems-on-list": P(b"](K\x01K\x02u"),
    "unhashable-key": P(b"}(]K\x01u"),
    "stack-underflow": P(b"t"),
    "no-stop": b"\x80\x04K\x01",
    "stop-two-items": P(b"K\x01K\x02"),
    "memo-miss": P(b"h\x05"),
    "huge-long1": P(b"\x8a\xff" + b"\x7f" * 255),
    "truncated": SEGFAULT[:40],
    "empty": b"",
    "text": b"not a pickle at all\n",
    "string-ids": pickle.dumps(network(points={"a": (0, 0), (0, 0): "a"}), protocol=4),
    "float-rowcol": pickle.dumps(network(points={k: (float(k // 2), 0.5) for k in range(4)}), protocol=4),
    "zero-layers": pickle.dumps(network(n_layers=0), protocol=4),
    "negative-layers": pickle.dumps(network(n_layers=-3), protocol=4),
    "huge-map": pickle.dumps(network(map_size=(10**30, 10**30)), protocol=4),
    "huge-map-int64": pickle.dumps(network(map_size=(2**40, 2**40)), protocol=4),
    "map-bool": pickle.dumps(network(map_size=(True, True)), protocol=4),
    "no-cells": pickle.dumps(network(cells=[]), protocol=4),
    "nan-latlon": pickle.dumps(network(cells=[[0, (float("nan"), 1.0), {}, [], 0]]), protocol=4),
    "string-latlon": pickle.dumps(network(cells=[[0, ("33.6", "-117"), {}, [], 0]]), protocol=4),
    "self-loop": pickle.dumps(network(cells=[[0, (33.6, -117.8), {0: [1.0] * 6}, [], 0]]), protocol=4),
    "duplicate-cell": pickle.dumps(network(cells=[[0, (33.6, -117.8), {}, [], 0]] * 2), protocol=4),
    "duplicate-rowcol": pickle.dumps(network(points={0: (0, 0), 1: (0, 0), 2: (1, 1), 3: (1, 0)}), protocol=4),
    "rowcol-outside": pickle.dumps(network(points={0: (0, 0), 1: (0, 1), 2: (9, 9), 3: (1, 0)}), protocol=4),
    "negative-rowcol": pickle.dumps(network(points={0: (0, 0), 1: (0, 1), 2: (-1, 1), 3: (1, 0)}), protocol=4),
    "huge-id": pickle.dumps(network(cells=[[10**40, (33.6, -117.8), {}, [], 0]]), protocol=4),
    "wrong-layer-count": pickle.dumps(
        network(cells=[[0, (33.6, -117.8), {1: [1.0]}, [], 0], [1, (33.6, -117.8), {}, [], 0]]), protocol=4
    ),
    "string-weight": pickle.dumps(
        network(cells=[[0, (33.6, -117.8), {1: ["x"] * 6}, [], 0], [1, (33.6, -117.8), {}, [], 0]]), protocol=4
    ),
    "more-cells-than-map": pickle.dumps(network(map_size=(1, 1)), protocol=4),
    "cells-not-list": pickle.dumps(network(cells={"a": 1}), protocol=4),
    "top-level-dict": pickle.dumps({"not": "a network"}, protocol=4),
}
#: Crafted inputs that are valid networks (they must import, exit 0).
VALID = {
    "valid-proto4": pickle.dumps(network(), protocol=4),
    "valid-proto2": pickle.dumps(network(), protocol=2),
    "valid-proto0": pickle.dumps(network(), protocol=0),
    "valid-numpy-scalars": pickle.dumps(
        network(cells=[[np.int64(0), (np.float64(33.6), np.float64(-117.8)), {}, [], np.int64(3)]]), protocol=4
    ),
    "valid-one-node": pickle.dumps(network(cells=[[0, (33.6, -117.8), {}, [], 0]]), protocol=4),
    "valid-int-latlon": pickle.dumps(network(cells=[[0, (33, -117), {}, [], 0]]), protocol=4),
}


@pytest.fixture(scope="module")
def crafted(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("crafted_pickles")
    for name, data in {**CRAFTED, **VALID}.items():
        (d / f"{name}.pkl").write_bytes(data)
    return d


@pytest.mark.parametrize("name", sorted(CRAFTED))
def test_crafted_pickle_refused_in_a_child(crafted, name):
    size = (crafted / f"{name}.pkl").stat().st_size
    code, err, rss = run_limited(["import-legacy", f"{name}.pkl", "-o", f"{name}.npz"], cwd=crafted)
    assert code == 2, f"exit {code} (a negative code is a signal: -11 is the segfault); stderr {err!r}"
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not (crafted / f"{name}.npz").exists()
    assert rss < 100 * MB + 40 * size, f"peak RSS {rss / MB:.0f} MB over the parent's for a {size}-byte pickle"


@pytest.mark.parametrize("name", sorted(VALID))
def test_crafted_valid_networks_import(crafted, name):
    code, err, _ = run_limited(["import-legacy", f"{name}.pkl", "-o", f"{name}.npz"], cwd=crafted)
    assert code == 0, err
    assert (crafted / f"{name}.npz").is_file()


def test_no_object_is_ever_fabricated():
    # In process as well: each crafted stream raises the typed error, nothing else.
    for name, data in CRAFTED.items():
        try:
            out = safe_load_pickle(data)
        except LegacyFormatError:
            continue
        # Passed the unpickler: only plain data came out (the schema check refuses it later).
        stack = [out]
        while stack:
            o = stack.pop()
            assert type(o) in (list, tuple, dict, int, float, str, bytes, bool, type(None)), (name, type(o))
            stack.extend(o.items() if isinstance(o, dict) else o if isinstance(o, (list, tuple)) else ())


AMPLIFIERS = {
    # 1 byte each: a new dict (64 bytes) / list per opcode.
    "empty-dicts": P(b"(" + b"}" * (2 * MB) + b"l"),
    "empty-lists": P(b"(" + b"]" * (2 * MB) + b"l"),
    # DUP: one reference per byte, appended to a list.
    "dup-appends": P(b"]K\x01(" + b"2" * (2 * MB) + b"e"),
    # Memo: every item memoised (a dict entry per 2 bytes).
    "memoize": P(b"(" + b"K\x01\x94" * (MB // 2) + b"l"),
    # Deep nesting that a recursive reader would die on.
    "deep-lists": P(b"]" * MB + b"a" * (MB - 1)),
}


@pytest.mark.parametrize("name", sorted(AMPLIFIERS))
def test_allocation_is_bounded_by_file_size(tmp_path, name):
    f = tmp_path / "amp.pkl"
    f.write_bytes(AMPLIFIERS[name])
    size = f.stat().st_size
    code, err, rss = run_limited(["import-legacy", f, "-o", tmp_path / "out.npz"], cwd=tmp_path)
    assert code == 2, err
    assert "Traceback" not in err
    # Measured, not assumed: the forked child's peak RSS over its parent's (modules imported).
    assert rss < 40 * size + 24 * MB, f"{name}: {rss / MB:.0f} MB for {size / MB:.1f} MB"


def test_real_networks_fit_the_allocation_budget():
    files = sorted(ALDRICH.glob("*.pkl")) + sorted((ALDRICH / "adaptive").glob("*.pkl"))
    if not files:
        pytest.skip(f"../shared not present ({ALDRICH} missing): the authors' networks")
    for f in files:
        data = f.read_bytes()
        assert safe_load_pickle(data) == pickle.loads(data)  # trusted file: the stdlib as the reference
