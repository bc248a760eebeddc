"""Crash safety: `spikenav train` SIGKILLed again and again, resumed each time, loses nothing.

Each launch runs the real CLI in a child process and is killed with SIGKILL, either by the
test after a seeded random delay or by the child itself at a seeded moment inside one phase
(a store transaction, before / after a checkpoint's rename, the final model write, the run's
setup). After every kill the store must pass ``PRAGMA integrity_check`` and every trial it
holds must survive to the end unchanged; the final ``model.npz`` must be byte-identical to an
uninterrupted run with the same seed.
"""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from spikenav.learning.agent import TrainConfig, train

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL") or sys.platform == "win32", reason="needs POSIX SIGKILL")

# 14 kills: each of the four in-turn moments is hit two or three times (a launch costs ~2 CPU-s).
TRIALS, SEED, KILLS = 50, 11, 14

#: Runs in the child: installs the self-kill for the phase asked, then runs the CLI.
CHILD = r"""
import os, signal, sys
phase, n = sys.argv[1], int(sys.argv[2])
argv = sys.argv[3:]
seen = [0]

def maybe_die():
    seen[0] += 1
    if seen[0] >= n:
        os.kill(os.getpid(), signal.SIGKILL)

TARGET = {"ckpt_before": "trial_", "ckpt_after": "trial_", "final": "model.npz", "setup": "config.json"}
if phase in TARGET:
    real_replace = os.replace
    def replace(src, dst, *a, **k):
        if TARGET[phase] in os.path.basename(str(dst)):
            if phase == "ckpt_after":
                real_replace(src, dst, *a, **k)
                maybe_die()
                return None
            maybe_die()  # the temporary file is complete, the rename not done
        return real_replace(src, dst, *a, **k)
    os.replace = replace
elif phase == "store":
    from spikenav.runs import trialstore
    real_init = trialstore.TrialStore.__init__
    def init(self, *a, **k):
        real_init(self, *a, **k)
        def trace(sql):
            if sql.lstrip().upper().startswith("INSERT INTO VISITS"):
                maybe_die()  # inside the trial's transaction: the trials row is in, some visits not
        self.db.set_trace_callback(trace)
    trialstore.TrialStore.__init__ = init

from spikenav.cli.main import main
sys.exit(main(argv))
"""


def store_snapshot(path: Path) -> tuple[str, dict]:
    """(integrity verdict, {trial: (trial row, visit rows)}) of a store, read after a kill."""
    if not path.exists():
        return "ok", {}
    db = sqlite3.connect(path)  # rolls back a hot journal left by a killed transaction
    try:
        verdict = "; ".join(r[0] for r in db.execute("PRAGMA integrity_check"))
        trials = {row[0]: row for row in db.execute("SELECT * FROM trials ORDER BY trial")}
        visits: dict = {}
        for row in db.execute("SELECT * FROM visits ORDER BY trial, seq"):
            visits.setdefault(row[0], []).append(row)
        return verdict, {t: (row, tuple(visits.get(t, ()))) for t, row in trials.items()}
    finally:
        db.close()


def test_sigkill_at_random_moments_loses_no_trial_and_ends_byte_identical(tmp_path):
    reference = tmp_path / "reference"
    train(reference, TrainConfig(trials=TRIALS, seed=SEED))
    _, ref_trials = store_snapshot(reference / "trials.sqlite")

    run = tmp_path / "killed"
    cli = ["train", "--trials", str(TRIALS), "--seed", str(SEED), "--out", str(run), "--resume", "--json"]
    rng = np.random.default_rng(20240607)
    survived: dict = {}  # every trial seen in the store after some kill -> its rows
    kills, phases, launches = 0, Counter(), 0
    finished = False
    while True:
        launches += 1
        assert launches < 4 * KILLS, "the run makes no progress"
        done = max(survived, default=0)
        if kills >= KILLS:
            phase, n = "none", 0  # enough kills: let the run finish
        elif launches == 1:
            phase, n = "setup", 1  # killed while creating the run: the next launch starts it afresh
        elif finished or done >= TRIALS or kills >= KILLS - 3:
            phase, n = "final", 1  # run every trial left, then die while writing model.npz
        else:
            # In turn, so every kind of moment is hit whatever the machine's speed; how far into
            # the kind (which trial, which visit, how long a wait) is random.
            phase = ("store", "ckpt_before", "timer", "ckpt_after")[(launches - 2) % 4]
            n = int(rng.integers(1, 4)) if phase != "store" else int(rng.integers(1, 20))
        child = subprocess.Popen(
            [sys.executable, "-c", CHILD, phase, str(n), *cli], stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        if phase == "timer":
            time.sleep(float(rng.uniform(0.3, 1.5)))
            child.send_signal(signal.SIGKILL)  # by the child's pid (a no-op if it already exited)
        _, err = child.communicate(timeout=120)
        killed = child.returncode == -signal.SIGKILL
        if killed:
            kills += 1
            phases[phase] += 1
        else:
            assert child.returncode == 0, err.decode()
            finished = True
        verdict, snap = store_snapshot(run / "trials.sqlite")
        assert verdict == "ok"
        for t, rows in snap.items():
            # A trial once in the store comes back unchanged (re-run after a kill or not).
            assert survived.setdefault(t, rows) == rows, f"trial {t} changed after a kill"
        assert sorted(snap) == list(range(1, len(snap) + 1)), "a gap in the stored trials"
        if not killed and kills >= KILLS:
            break

    assert kills >= KILLS
    assert len(phases) >= 5, phases  # timer, store, both sides of a checkpoint rename, final, setup
    verdict, final = store_snapshot(run / "trials.sqlite")
    assert verdict == "ok"
    lost = [t for t in survived if final.get(t) != survived[t]]
    assert lost == [], f"trials lost: {lost}"
    assert sorted(final) == list(range(1, TRIALS + 1))  # no trial missing, none twice
    assert final == ref_trials
    assert (run / "model.npz").read_bytes() == (reference / "model.npz").read_bytes()
    assert [p.name for p in run.rglob(".*.tmp")] == []  # a killed writer's temporary files are cleaned up
    print(
        f"\ncrash safety: {kills} SIGKILLs survived over {launches} launches, phases {dict(phases)}, "
        f"trials lost: {len(lost)}, trials {len(final)}"
    )


def test_one_trainer_per_run_directory_and_stale_temps_removed(tmp_path):
    from spikenav._util.atomic import atomic_write, remove_stale_temps
    from spikenav.learning.agent import RunError, run_lock

    run = tmp_path / "run"
    run.mkdir()
    with run_lock(run):
        with pytest.raises(RunError, match="another process"):
            train(run, TrainConfig(trials=1, seed=1))
    assert not (run / "config.json").exists()
    # A writer that dies mid-write leaves only its temporary file; the target keeps its old bytes.
    target = run / "data.bin"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as fh:
            fh.write(b"new, half")
            raise RuntimeError("killed")
    assert target.read_bytes() == b"old" and list(run.glob(".*.tmp")) == []
    stale = run / ".data.bin.abcd1234.tmp"
    stale.write_bytes(b"half")
    keep = run / ".hidden"
    keep.write_bytes(b"x")
    assert remove_stale_temps(run) == [stale]
    assert not stale.exists() and keep.exists() and target.exists()
