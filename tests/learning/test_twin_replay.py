"""Replaying a recovered schedule: refusals, folds, and the replay's learning on a small world."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from spikenav import Model
from spikenav.cli.main import main
from spikenav.learning.schedule import ScheduleError
from spikenav.paper.training_replay import check_same_waypoints, waypoint_folds

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reproduce"))
from repro_helpers import write_network_pickle


def test_folds_partition_the_waypoints_and_follow_the_seed():
    parts = waypoint_folds(243, 3, seed=1)
    allv = np.concatenate(parts)
    assert sorted(allv.tolist()) == list(range(243)) and [len(p) for p in parts] == [81, 81, 81]
    assert all(np.array_equal(a, b) for a, b in zip(parts, waypoint_folds(243, 3, seed=1)))
    assert not np.array_equal(parts[0], waypoint_folds(243, 3, seed=2)[0])


def test_a_world_with_other_waypoints_is_refused_naming_the_first_mismatch():
    a, b = Model.grid(3, 3, 5.0).graph, Model.grid(3, 4, 5.0).graph
    with pytest.raises(ScheduleError, match="9 waypoints, the schedule's network 12"):
        check_same_waypoints(a, b)
    x, y = Model.grid(3, 3, 5.0, removed=[(0, 0)]).graph, Model.grid(3, 3, 5.0, removed=[(2, 2)]).graph
    with pytest.raises(ScheduleError, match=r"waypoint 0 is \(0, 1\) in the world, \(0, 0\) in the schedule"):
        check_same_waypoints(x, y)
    check_same_waypoints(a, Model.grid(3, 3, 5.0).graph)  # the same map passes


def test_schedule_refusals_are_one_line(tmp_path, capsys):
    not_sched = tmp_path / "routes"
    not_sched.mkdir()
    (not_sched / "a.txt").write_text("x")
    assert main(["train", "--world", "aldrich", "--schedule", str(not_sched), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no per-trial snapshots" in err and str(not_sched) in err
    assert main(["train", "--schedule", str(not_sched), "--out", str(tmp_path / "o")]) == 2
    assert "--world aldrich" in capsys.readouterr().err
    bad = tmp_path / "wps"
    bad.mkdir()
    write_network_pickle(bad / "wp_1.pkl", 3, 3)
    (bad / "wp_2.pkl").write_bytes(b"not a pickle")
    assert main(["train", "--world", "aldrich", "--schedule", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "wp_2.pkl" in err
    assert not (tmp_path / "o").exists()
