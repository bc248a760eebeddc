"""Training under sensor faults: trials complete, fault counts are recorded, delays stay finite in [1, 10]."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

import spikenav
from spikenav.core.layers import Calibration, LayerError
from spikenav.learning.agent import RunError, TrainConfig, train
from spikenav.learning.eprop import EpropError, eligibility, update
from spikenav.model import Model
from spikenav.runs.trialstore import TrialStore
from spikenav.worlds import FAULT_KINDS, SensorFaults

#: A small open park keeps the per-run truth computation short.
SMALL = {"rows": 7, "cols": 7, "root_zones": [], "n_pedestrians": 2}


def small_config(**kw) -> TrainConfig:
    settings = {"trials": 3, "seed": 2, "calibration_drives": 8, "world_overrides": dict(SMALL), **kw}
    return TrainConfig(**settings)


@pytest.mark.parametrize("kind", FAULT_KINDS + ("all",))
def test_a_trial_under_each_fault(tmp_path, kind):
    spec = f"{kind}={0.1 if kind == 'all' else 0.3}"
    s = train(tmp_path / "r", small_config(), faults=spec)
    assert s.trials == 3
    kinds = FAULT_KINDS if kind == "all" else (kind,)
    for k in kinds:
        assert s.faults.get(k, 0) > 0, s.faults
    for k in set(FAULT_KINDS) - set(kinds):
        assert k not in s.faults
    values = spikenav.load(s.model).layers.values
    assert np.all(np.isfinite(values)) and values.min() >= 1.0 and values.max() <= 10.0
    with TrialStore(tmp_path / "r" / "trials.sqlite") as st:
        rows = st.trials()
        assert [r["trial"] for r in rows] == [1, 2, 3]
        assert all(r["faults"][kinds[0]] >= 0 for r in rows)
        assert sum(r["faults"][kinds[0]] for r in rows) == s.faults[kinds[0]] == st.fault_totals()[kinds[0]]
        for v in st.visits():
            if v["reached"]:
                for c in ("cost_current", "cost_obstacle", "cost_slope"):
                    assert 1.0 <= v[c] <= 10.0
    cfg = json.loads((tmp_path / "r" / "config.json").read_text())
    assert SensorFaults.from_dict(cfg["config"]["faults"]) == SensorFaults.parse(spec)


def test_faulted_run_is_reproducible_and_resumes_identically(tmp_path):
    full = train(tmp_path / "full", small_config(trials=6), faults="harsh")
    train(tmp_path / "cut", small_config(trials=6), faults="harsh", stop_after=2)
    with pytest.raises(RunError, match="faults"):
        train(tmp_path / "cut", resume=True, faults="mild")
    cut = train(tmp_path / "cut", resume=True)
    assert (tmp_path / "cut" / "model.npz").read_bytes() == (tmp_path / "full" / "model.npz").read_bytes()
    assert cut.faults == full.faults and full.faults["gps_dropout"] > 0


def test_fault_free_runs_record_no_faults(tmp_path):
    s = train(tmp_path / "r", small_config())
    assert s.faults == {}
    with TrialStore(tmp_path / "r" / "trials.sqlite") as st:
        assert all(set(r["faults"].values()) == {0} for r in st.trials())


def test_non_finite_measurements_never_reach_a_delay():
    m = Model.grid(3, 3, 5.0)
    before = m.layers.values.copy()
    nodes = [1, 2, 5]
    elig = np.ones(m.graph.n_nodes)
    update(m.layers, m.graph, nodes, {"current": np.array([np.nan, np.inf, -np.inf])}, elig)
    assert np.array_equal(m.layers.values, before)  # skipped, not clamped to 1 or 10
    update(m.layers, m.graph, nodes, {"current": np.array([np.inf, 7.0, np.nan])}, elig)
    into2 = m.graph.in_edges[m.graph.in_indptr[2] : m.graph.in_indptr[3]]
    assert np.allclose(m.layers["current"][into2], 4.0)  # 1 + 0.5 * (7 - 1)
    for bad_elig in (np.full(9, np.nan), np.full(9, np.inf), -np.ones(9), np.ones(4)):
        with pytest.raises(EpropError):
            update(m.layers, m.graph, nodes, {"current": np.ones(3) * 5}, bad_elig)
    for delta in (np.nan, np.inf, -0.5):
        with pytest.raises(EpropError):
            update(m.layers, m.graph, nodes, {"current": np.ones(3) * 5}, elig, delta=delta)
    with pytest.raises(EpropError):
        update(m.layers, m.graph, [1, 99], {}, elig)
    with pytest.raises(EpropError):
        update(m.layers, m.graph, nodes, {}, elig, timeout_node=-1)
    v = m.layers.values
    assert np.all(np.isfinite(v)) and v.min() >= 1.0 and v.max() <= 10.0
    assert eligibility(np.array([0, 1, -1]), 2).tolist() == pytest.approx([0.96**2, 0.96, 0.0])


def test_calibration_clamps_outliers_and_refuses_broken_readings():
    cal = Calibration(mean=2.0, sd=0.5)  # band [1, 3]
    costs = cal.to_cost(np.array([0.0, 1.0, 2.0, 3.0, 50.0, np.nan, np.inf, -np.inf]))
    assert costs[:5].tolist() == [1.0, 1.0, 5.5, 10.0, 10.0]
    assert np.isnan(costs[5:]).all()
    assert np.isnan(cal.to_cost(np.inf)) and np.isnan(Calibration(1.0, 0.0).to_cost(np.inf))
    for bad in ({"mean": np.nan, "sd": 1.0}, {"mean": 1.0, "sd": -1.0}, {"mean": 1.0, "sd": np.inf}):
        with pytest.raises(LayerError):
            Calibration(**bad)


def test_version_1_trial_store_is_upgraded(tmp_path):
    path = tmp_path / "trials.sqlite"
    db = sqlite3.connect(path)
    db.executescript("""
        CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);
        INSERT INTO meta VALUES ('format', 'spikenav-trials'), ('version', '1');
        CREATE TABLE trials(trial INTEGER PRIMARY KEY, start INTEGER, goal INTEGER, planned_path TEXT,
            driven_path TEXT, timed_out INTEGER, timeout_node INTEGER, delay_cost INTEGER, normalized_cost REAL,
            spikes INTEGER, sim_seconds REAL, sim_time_s REAL, mse_truth REAL);
        INSERT INTO trials VALUES (1, 0, 5, '[[0, 0]]', '[[0, 0]]', 0, NULL, 4, 4.0, 9, 30.0, 30.0, 2.5);
    """)
    db.commit()
    db.close()
    with TrialStore(path) as st:
        assert st.trials()[0]["faults"] == {} and st.summary()["trials"] == 1
        assert st.get_meta("version") == 1  # opening (reading) never writes to the store
        st.set_meta("note", "x")  # the first write upgrades it
        assert st.trials()[0]["faults"] == {}
        assert st.get_meta("version") == 3 and st.integrity_check() == "ok"
        assert st.db.execute("PRAGMA journal_mode").fetchone()[0] == "delete"


def test_train_cli_faults(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "spikenav.cli", "train", "--trials", "2", "--seed", "1", "--out", str(out)]
    r = subprocess.run(
        cmd + ["--faults", "gps_dropout=0.2,current_spike=0.1", "--json"], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["faults"]["gps_dropout"] > 0 and d["faults"]["gps_held"] == d["faults"]["gps_dropout"]
    assert d["faults"]["current_spike"] > 0 and "imu_spike" not in d["faults"]
    for bad in ("gps_dropout=2", "sunspots"):
        r = subprocess.run(cmd + ["--resume", "--faults", bad], capture_output=True, text=True)
        assert r.returncode == 2 and "fault" in r.stderr and "Traceback" not in r.stderr
