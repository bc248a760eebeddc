"""The schedule recovered from per-trial snapshots, and each rule checked on it.

A synthetic schedule is generated here: trials planned with the SWP on a small network in the
authors' pickle format, learned with a plain-Python copy of the release's training-time
``eProp`` (not spikenav's), each snapshot written as the authors' code saved them; one trial
times out, one snapshot repeats its predecessor and one merges two trials. Then the recovery
must give back the generated chains, and only the driven rule may explain them.
"""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

from spikenav.cli.main import main
from spikenav.formats.authors.legacy import LEGACY_QUERY
from spikenav.learning.eprop import eligibility
from spikenav.learning.schedule import read_snapshots, recover_schedule
from spikenav.model import import_legacy
from spikenav.paper.training_authors import check_schedule, match_log, read_log

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reproduce"))
from repro_helpers import shared, write_network_pickle

BLOCKED = 5


def _save(path: Path, net: list) -> None:
    path.write_bytes(pickle.dumps(net))


def _edge_weights(net: list) -> dict:
    return {(cell[0], nb): w for cell in net[3] for nb, w in cell[2].items()}


def generate(folder: Path, rng_seed: int = 0):
    """Write wp_1..wp_N; returns the chains (legacy ids, start first) and timeout targets per trial."""
    base = folder.parent / "base.pkl"
    write_network_pickle(base, 5, 5)
    net = pickle.loads(base.read_bytes())
    rng = np.random.default_rng(rng_seed)
    at = 12  # the robot starts at the centre
    trials, snap = [], 0
    plan_specs = [(0, None), (4, None), (24, None), (20, 2), (2, None), (22, None), (14, None)]
    for k, (goal, cut) in enumerate(plan_specs):
        _save(folder.parent / "now.pkl", net)
        model = import_legacy(folder.parent / "now.pkl")
        plan = model.plan(at, goal, planner="swp", layers=list(LEGACY_QUERY), readout="legacy")
        e = eligibility(plan.first_spike, plan.steps)
        path = list(plan.nodes)
        reached = path if cut is None else path[: cut + 1]
        w = _edge_weights(net)
        for a, b in zip(reached[:-1], reached[1:]):  # the release's eProp: the driven edge, the source's trace
            costs = [float(rng.uniform(1, 10)), float(rng.uniform(1, 10)), -1, -1, float(rng.uniform(1, 10)), -1]
            for j, c in enumerate(costs):
                if c != -1:
                    w[(a, b)][j] += 0.5 * (c - w[(a, b)][j]) * e[a]
            net[3][b][4] += 1
        timeout = None
        if cut is not None:
            a, timeout = reached[-1], path[cut + 1]
            w[(a, timeout)][BLOCKED] += 0.5 * (10 - w[(a, timeout)][BLOCKED]) * e[a]
        trials.append((reached, timeout))
        at = reached[-1]
        if k == 4:  # trials 5 and 6 (there and back) end up in one snapshot (merged)
            continue
        snap += 1
        _save(folder / f"wp_{snap}.pkl", net)
        if k == 1:  # a snapshot saved twice
            snap += 1
            _save(folder / f"wp_{snap}.pkl", net)
    return trials


@pytest.fixture(scope="module")
def schedule(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sched") / "wps"
    folder.mkdir()
    return folder, generate(folder)


def test_recovery_gives_back_the_generated_chains(schedule):
    folder, trials = schedule
    models, problems = read_snapshots(folder)
    assert problems == []
    rec = recover_schedule(models)
    assert [t.snapshot for t in rec] == [1, 2, 3, 4, 5, 6, 7]
    assert "equals its predecessor" in rec[2].problem
    assert "merged" in rec[5].problem
    ok = [t for t in rec if t.ok]
    want = [trials[0], trials[1], trials[2], trials[3], trials[6]]
    assert [(t.chain, t.timeout_node) for t in ok] == [(list(c), to) for c, to in want]
    assert trials[3][1] is not None and rec[4].visits == {n: 1 for n in trials[3][0][1:]}


def test_only_the_driven_rule_explains_the_schedule(schedule):
    folder, _ = schedule
    res = check_schedule(folder)
    assert res["explained"] == {"driven": 5, "incoming": 0, "text": 0}
    assert res["timeouts"] == 1
    assert [u["snapshot"] for u in res["unexplained"]["driven"]] == [3, 6]


def test_a_blocked_change_off_the_trace_is_not_explained(tmp_path):
    folder = tmp_path / "wps"
    folder.mkdir()
    net0 = write_network_pickle(tmp_path / "base.pkl", 5, 5)
    net = pickle.loads(net0.read_bytes())
    model = import_legacy(net0)
    plan = model.plan(12, 2, planner="swp", layers=list(LEGACY_QUERY), readout="legacy")
    e = eligibility(plan.first_spike, plan.steps)
    a, b = plan.nodes[0], plan.nodes[1]
    w = _edge_weights(net)
    w[(a, b)][BLOCKED] += 0.5 * (10 - w[(a, b)][BLOCKED]) * e[a]
    _save(folder / "wp_1.pkl", net)
    res = check_schedule(folder)
    assert res["timeouts"] == 1 and res["explained"]["driven"] == 1
    assert res["trials"][0]["timeout"] == list(model.graph.cell(b))
    w[(a, b)][BLOCKED] += 0.0123
    _save(folder / "wp_1.pkl", net)
    assert "not delta e (10 - D)" in check_schedule(folder)["unexplained"]["driven"][0]["why"]


def test_bad_snapshots_name_the_file_and_the_rest_is_read(tmp_path, capsys):
    folder = tmp_path / "wps"
    folder.mkdir()
    generate(folder)
    (folder / "wp_2.pkl").unlink()  # a gap
    write_network_pickle(folder / "wp_5.pkl", 3, 3)  # another map
    (folder / "wp_6.pkl").write_bytes(pickle.dumps({"not": "a network"}))
    assert main(["reproduce", "training", "--checkpoints", str(folder)]) == 2
    cap = capsys.readouterr()
    err = [line for line in cap.err.splitlines() if line.startswith("spikenav")]
    assert len(err) == 1 and "wp_2.pkl" in err[0] and "2 more" in err[0]
    assert "wp_5.pkl: a map of 9 waypoints" in cap.err and "wp_6.pkl: not a network pickle" in cap.err
    # wp_0 -> wp_1 and wp_3 -> wp_4 are still checked; the transitions into wp_3 and wp_7 have no predecessor
    assert "rule driven: explains 2 of 4 transitions" in cap.out and "wp_6.pkl is missing or unreadable" in cap.out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["reproduce", "training", "--checkpoints", str(empty)]) == 2
    assert "no per-trial snapshots" in capsys.readouterr().err


def test_the_authors_first_trials(tmp_path):
    """wp_1..wp_45: the driven rule explains every transition but wp_21 (== wp_20); log.txt's 40 match."""
    src = shared("wps")
    sub = tmp_path / "wps"
    sub.mkdir()
    for n in range(1, 46):
        (sub / f"wp_{n}.pkl").symlink_to(src / f"wp_{n}.pkl")
    res = check_schedule(sub)
    assert res["explained"] == {"driven": 44, "incoming": 0, "text": 0}
    assert res["unexplained"]["driven"] == [
        {"snapshot": 21, "why": "the snapshot equals its predecessor (no delay changed)"}
    ]
    log = match_log(res["trials"], read_log(shared("log.txt")))
    assert log == {"log_trials": 40, "matched": 40, "first_mismatch": None}
