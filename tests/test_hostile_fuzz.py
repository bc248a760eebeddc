"""Fuzzing the CLI: mutated model files, network pickles, route logs, TOML SPECs and trial stores.

Hypothesis mutates valid seed inputs (byte flips, inserts, deletes, truncation, member-level
edits of zip archives, SQL-level edits of stores with NULL, text, huge and non-finite values)
and drives the real ``spikenav`` command that reads each input, every example in its own
forked child (``tests/fuzz_server.py``) under ``RLIMIT_AS``. Each example must end with exit
code 0 or 2, no traceback, at most one line on stderr when it fails, and within bounded time
and memory, both *measured*: wall time by the server, peak RSS by ``os.wait4``.

``SPIKENAV_FUZZ_EXAMPLES`` (default 100) is the total number of examples, split over the
five formats; examples are derandomised in CI (same inputs every run) unless
``SPIKENAV_FUZZ_SEED`` is set.
"""

from __future__ import annotations

import io
import os
import pickle
import shutil
import sqlite3
import subprocess
import sys
import zipfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from fuzz_server import ForkServer
from spikenav import Model
from spikenav.formats.modelfile import dumps
from spikenav.runs.trialstore import TRIAL_FIELDS

TOTAL = int(os.environ.get("SPIKENAV_FUZZ_EXAMPLES", "100"))
SHARE = {"model": 0.25, "pickle": 0.25, "routes": 0.15, "toml": 0.2, "store": 0.15}
MB = 1 << 20
AS_LIMIT = 3 << 30
#: Measured bounds an example may not pass: memory over the server's own RSS, and wall time.
RSS_BOUND = 600 * MB
WALL_BOUND = 60.0
STATS: Counter = Counter()
WORST = {"rss": 0, "wall": 0.0}


def _settings(kind: str):
    n = max(1, round(TOTAL * SHARE[kind]))
    fuzz_seed = os.environ.get("SPIKENAV_FUZZ_SEED")
    s = settings(
        max_examples=n,
        deadline=None,
        derandomize=fuzz_seed is None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    return (lambda f: seed(int(fuzz_seed))(s(f))) if fuzz_seed is not None else s


@pytest.fixture(scope="module")
def server():
    s = ForkServer(AS_LIMIT, WALL_BOUND)
    yield s
    s.close()
    print(
        f"\nfuzz: {sum(STATS.values())} examples, exit codes {dict(STATS)}, worst peak RSS "
        f"{WORST['rss'] / MB:.0f} MB over the server's, worst wall {WORST['wall']:.2f} s"
    )


def check(result: dict, what: str) -> None:
    code, err = result["code"], result["stderr"]
    STATS[code] += 1
    WORST["rss"] = max(WORST["rss"], result["rss"])
    WORST["wall"] = max(WORST["wall"], result["wall"])
    assert code in (0, 2), f"{what}: exit {code} (negative: killed by signal {-code}); stderr {err[-2000:]!r}"
    assert "Traceback" not in err, f"{what}: {err[-2000:]}"
    if code == 2:
        assert len(err.strip().splitlines()) == 1, f"{what}: not one line: {err[-2000:]!r}"
    assert result["rss"] < RSS_BOUND, f"{what}: peak RSS {result['rss'] / MB:.0f} MB over the server's"
    assert result["wall"] < WALL_BOUND, f"{what}: {result['wall']:.1f} s"


# ---------------------------------------------------------------------- mutations
TOKENS = [
    b"[",
    b"]",
    b"{",
    b"}",
    b"(",
    b")",
    b",",
    b"=",
    b".",
    b'"',
    b"'",
    b"\n",
    b"nan",
    b"inf",
    b"-1",
    b"1e308",
    b"9" * 30,
    b"\x00",
    b"\xff",
    b"[[[[[[[[",
    b"a.b.c.d.e.f",
    b"True",
    b"None",
]

mutation = st.one_of(
    st.tuples(st.just("flip"), st.integers(0, 1 << 30), st.integers(1, 255)),
    st.tuples(
        st.just("insert"),
        st.integers(0, 1 << 30),
        st.one_of(st.binary(min_size=1, max_size=12), st.sampled_from(TOKENS)),
    ),
    st.tuples(st.just("delete"), st.integers(0, 1 << 30), st.integers(1, 64)),
    st.tuples(st.just("truncate"), st.integers(0, 1 << 30), st.just(0)),
    st.tuples(st.just("repeat"), st.integers(0, 1 << 30), st.integers(2, 2000)),
)


def mutate(data: bytes, muts) -> bytes:
    b = bytearray(data)
    for op, pos, arg in muts:
        if not b:
            b = bytearray(b"\x00")
        i = pos % len(b)
        if op == "flip":
            b[i] ^= arg
        elif op == "insert":
            b[i:i] = arg
        elif op == "delete":
            del b[i : i + arg]
        elif op == "truncate":
            del b[i:]
        elif op == "repeat":  # a short slice repeated: deep nesting, long runs, amplification
            piece = bytes(b[i : i + 4]) or b"["
            b[i:i] = piece * arg
    return bytes(b)


# ---------------------------------------------------------------------- seeds
@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("fuzz_seeds")
    m = Model.grid(5, 5, 5.0, removed=[(2, 2)], origin=(33.6, -117.8))
    m.layers.values = np.random.default_rng(4).uniform(1, 10, m.layers.values.shape)
    (d / "model.npz").write_bytes(dumps(m))
    # A 6 x 6 network in the authors' format (numpy float64 scalars, as in theirs).
    points, cells = {}, []
    for k in range(36):
        rc = (k // 6, k % 6)
        points[k], points[rc] = rc, k
    for k in range(36):
        r, c = k // 6, k % 6
        nbs = {}
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if (dr or dc) and 0 <= r + dr < 6 and 0 <= c + dc < 6:
                    nbs[(r + dr) * 6 + c + dc] = [np.float64(1 + (k * 7 + j) % 9) for j in range(6)]
        cells.append([k, (np.float64(33.6 + 4.5e-5 * r), np.float64(-117.8 + 5.4e-5 * c)), nbs, [], 1])
    (d / "net.pkl").write_bytes(pickle.dumps([[6, 6], 6, points, cells], protocol=4))
    rec = "[[0.0, 0, 0.0, 0, 1, 0.0, 0], [10.5, 20, 31.2, 1, 40, 0.3, 5], [9.8, 18, 29.0, 0, 38, 0.1, 4]]"
    for planner in ("spike", "astar", "RRT"):
        (d / f"{planner}_0-0_2-2.txt").write_text(f"[(0, 0), (1, 1), (2, 2)]\n{rec}\n")
    (d / "spec.toml").write_text(
        '[sweep]\nexperiments = ["table2", "table1"]\nseed = [0, 1]\ntrials = [2]\n'
        'tau = [10, 25.5]\nlayers = ["current,obstacle,slope,blocked"]\ngrid = [9]\nroutes = 3\n'
    )
    # A sweep folder holding another SPEC: a valid mutated SPEC is refused after full validation
    # ("already holds a sweep"), so no example trains anything.
    other = d / "other_sweep"
    other.mkdir()
    (other / "spec.toml").write_text('[sweep]\nexperiments = ["table2"]\nseed = [7]\n')
    from spikenav.sweep.store import SweepStore

    SweepStore(other / "results.sqlite").close()
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "train", "--out", str(d / "run"), "--trials", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    return d


@st.composite
def zip_mutation(draw, raw: bytes):
    """Mutate the zip bytes themselves, or one member's content (then rezip: a valid archive)."""
    if draw(st.booleans()):
        return mutate(raw, draw(st.lists(mutation, min_size=1, max_size=4)))
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        parts = {n: zf.read(n) for n in zf.namelist()}
    name = draw(st.sampled_from(sorted(parts)))
    parts[name] = mutate(parts[name], draw(st.lists(mutation, min_size=1, max_size=4)))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for k, v in parts.items():
            zf.writestr(k, v)
    return out.getvalue()


MODEL_COMMANDS = {
    "plan": ["plan", "--start", "0,0", "--goal", "4,4", "--model", "m.npz"],
    "export-nir": ["export-nir", "--model", "m.npz", "-o", "out.nir"],
    "neurocost": ["neurocost", "--model", "m.npz"],
    "evaluate": ["evaluate", "--model", "m.npz"],
}


@_settings("model")
@given(data=st.data())
def test_fuzz_model_files(server, seeds, tmp_path_factory, data):
    raw = (seeds / "model.npz").read_bytes()
    d = tmp_path_factory.mktemp("fm")
    (d / "m.npz").write_bytes(data.draw(zip_mutation(raw)))
    cmd = data.draw(st.sampled_from(sorted(MODEL_COMMANDS)))
    check(server.run(MODEL_COMMANDS[cmd], d), f"model {cmd}")


@_settings("pickle")
@given(muts=st.lists(mutation, min_size=1, max_size=6))
def test_fuzz_network_pickles(server, seeds, tmp_path_factory, muts):
    d = tmp_path_factory.mktemp("fp")
    (d / "n.pkl").write_bytes(mutate((seeds / "net.pkl").read_bytes(), muts))
    check(server.run(["import-legacy", "n.pkl", "-o", "out.npz"], d), "pickle")


@_settings("routes")
@given(muts=st.lists(mutation, min_size=1, max_size=6), which=st.sampled_from(["spike", "astar", "RRT"]))
def test_fuzz_route_logs(server, seeds, tmp_path_factory, muts, which):
    d = tmp_path_factory.mktemp("fr")
    (d / "routes").mkdir()
    for p in seeds.glob("*_0-0_2-2.txt"):
        shutil.copy(p, d / "routes" / p.name)
    log = d / "routes" / f"{which}_0-0_2-2.txt"
    log.write_bytes(mutate(log.read_bytes(), muts))
    check(
        server.run(["reproduce", "table1", "--network", seeds / "net.pkl", "--routes", "routes", "--json"], d),
        "route log",
    )


@_settings("toml")
@given(muts=st.lists(mutation, min_size=1, max_size=6))
def test_fuzz_sweep_specs(server, seeds, tmp_path_factory, muts):
    d = tmp_path_factory.mktemp("ft")
    (d / "spec.toml").write_bytes(mutate((seeds / "spec.toml").read_bytes(), muts))
    check(server.run(["sweep", "spec.toml", "--scheduler", "serial", "--out", seeds / "other_sweep"], d), "spec")


STORE_VALUES = st.one_of(
    st.none(),
    st.text(max_size=20),
    st.sampled_from(["nan", "inf", "[[1", "{}", "[]", '{"a": "b"}']),
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.binary(max_size=16),
)
STORE_COLUMNS = {
    "trials": list(TRIAL_FIELDS),
    "visits": ["node", "row", "col", "reached", "seconds", "current_mean_A", "cost_current", "slope_readings"],
    "meta": ["value"],
}


@_settings("store")
@given(
    edits=st.lists(
        st.tuples(st.sampled_from(sorted(STORE_COLUMNS)), st.integers(0, 50), STORE_VALUES, st.integers(0, 1)),
        min_size=1,
        max_size=4,
    )
)
def test_fuzz_trial_stores(server, seeds, tmp_path_factory, edits):
    d = tmp_path_factory.mktemp("fs")
    run = d / "run"
    shutil.copytree(seeds / "run", run)
    db = sqlite3.connect(run / "trials.sqlite")
    with db:
        for table, col_pick, value, row_pick in edits:
            cols = STORE_COLUMNS[table]
            col = cols[col_pick % len(cols)]
            rowids = [r[0] for r in db.execute(f"SELECT rowid FROM {table}")]
            if rowids:
                db.execute(f"UPDATE {table} SET {col} = ? WHERE rowid = ?", (value, rowids[row_pick % len(rowids)]))
    db.close()
    # done == trials: the store is read and checked, then the final model written (no trial runs).
    check(server.run(["train", "--out", run, "--resume", "--trials", "2", "--json"], d), "store")
