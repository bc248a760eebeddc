"""The learning loop: reproducibility, resume, and learning against the world's truth."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import spikenav
from spikenav.core.graph import WaypointGraph
from spikenav.learning.agent import RunError, TrainConfig, train
from spikenav.learning.explore import levy_goal, levy_step, mantegna_sigma
from spikenav.runs.trialstore import TrialStore


def test_mantegna_sigma_beta_1_5():
    # Closed form for beta = 1.5: sigma_u ~= 0.6966 (Yang 2010).
    assert mantegna_sigma(1.5) == pytest.approx(0.6966, abs=1e-4)


def test_levy_steps_are_heavy_tailed_and_goals_valid():
    rng = np.random.default_rng(0)
    steps = np.array([levy_step(rng) for _ in range(20000)])
    # Heavy tail: far more mass beyond 10x the median than a Gaussian or exponential would give.
    assert np.mean(steps > 10 * np.median(steps)) > 0.01
    g = WaypointGraph.grid(17, 17, 5.0, removed=[(5, 5), (5, 6)])
    for _ in range(500):
        cur = int(rng.integers(g.n_nodes))
        goal = levy_goal(g, cur, rng)
        assert g.grid_distance(cur, goal) >= 2


def test_same_seed_same_run(tmp_path):
    a = train(tmp_path / "a", TrainConfig(trials=8, seed=3))
    b = train(tmp_path / "b", TrainConfig(trials=8, seed=3))
    assert (tmp_path / "a" / "model.npz").read_bytes() == (tmp_path / "b" / "model.npz").read_bytes()
    with TrialStore(tmp_path / "a" / "trials.sqlite") as sa, TrialStore(tmp_path / "b" / "trials.sqlite") as sb:
        assert sa.trials() == sb.trials()
        assert sa.visits() == sb.visits()
    c = train(tmp_path / "c", TrainConfig(trials=8, seed=4))
    assert (tmp_path / "c" / "model.npz").read_bytes() != (tmp_path / "a" / "model.npz").read_bytes()
    assert a.trials == b.trials == c.trials == 8


def test_resume_after_interruption_gives_identical_model(tmp_path):
    train(tmp_path / "full", TrainConfig(trials=12, seed=5))
    train(tmp_path / "cut", TrainConfig(trials=12, seed=5), stop_after=5)
    assert not (tmp_path / "cut" / "model.npz").exists()
    with pytest.raises(RunError):
        train(tmp_path / "cut", TrainConfig(trials=12, seed=5))  # refuses to overwrite without --resume
    train(tmp_path / "cut", resume=True, stop_after=3)
    s = train(tmp_path / "cut", resume=True)
    assert s.trials == 12
    assert (tmp_path / "cut" / "model.npz").read_bytes() == (tmp_path / "full" / "model.npz").read_bytes()
    with TrialStore(tmp_path / "cut" / "trials.sqlite") as a, TrialStore(tmp_path / "full" / "trials.sqlite") as b:
        assert a.trials() == b.trials()


def test_error_against_truth_decreases_over_100_trials(tmp_path):
    s = train(tmp_path / "r", TrainConfig(trials=100, seed=0))
    with TrialStore(tmp_path / "r" / "trials.sqlite") as st:
        mse = np.array([t["mse_truth"] for t in st.trials()])
    assert len(mse) == 100
    assert mse[-1] < 0.9 * mse[0]
    # Mostly downhill: the later half is below the earlier half on average.
    assert mse[50:].mean() < mse[:50].mean()
    m = spikenav.load(s.model)
    assert m.meta["trials"] == 100


def test_train_cli_json(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "train", "--trials", "3", "--seed", "1", "--out", str(out), "--json"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("trials", "timeouts", "sim_hours", "wall_s", "mse_truth_first", "mse_truth_last", "model"):
        assert key in d
    assert spikenav.load(d["model"]).graph.n_nodes > 0
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "train", "--trials", "3", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--resume" in r.stderr and "Traceback" not in r.stderr


def test_learned_map_ranks_hill_and_tree_rows_costly(tmp_path):
    """After training, edges the world says are steep / near trees are learned as costlier."""
    from spikenav.learning.agent import load_truth

    s = train(tmp_path / "r", TrainConfig(trials=150, seed=2))
    m = spikenav.load(s.model)
    truth = load_truth(tmp_path / "r")
    # Edges driven: their slope delay always moved off its initial 1. (The default rule is now the
    # authors' training rule, which moves only the driven edges: 481 of 1696 after 150 trials here;
    # the text rule moved every edge into an entered waypoint, > 500.)
    visited = m.layers["slope"] != 1.0
    assert visited.sum() > 400, "too few edges learned to judge"
    for layer in ("slope", "obstacle"):
        learned, true = m.layers[layer], truth[layer]
        hi = visited & (true >= np.quantile(true[visited], 0.8))
        lo = visited & (true <= np.quantile(true[visited], 0.2))
        # The costliest fifth by the world's truth (the hill; the tree rows) is learned clearly costlier
        # than the cheapest fifth.
        assert learned[hi].mean() > learned[lo].mean() + 0.5, layer
