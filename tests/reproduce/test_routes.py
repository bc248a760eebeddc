"""Route-log parsing: unusable logs are skipped with a warning naming the file, never executed."""

from __future__ import annotations

import warnings

import pytest
from repro_helpers import record, write_log, write_network_pickle

from spikenav.formats.authors.routes import (
    RouteLogError,
    RouteLogWarning,
    parse_route_name,
    read_route_log,
    read_route_logs,
)
from spikenav.model import import_legacy

GOOD = [(0, 0), (1, 1), (2, 2)]


@pytest.fixture
def model(tmp_path):
    return import_legacy(write_network_pickle(tmp_path / "net.pkl", 4, 4, removed=[(3, 0)]))


def test_parse_name():
    assert parse_route_name("astar_0-0_11-3.txt") == ("astar", (0, 0), (11, 3))
    assert parse_route_name("incomplete_spike_2-14_7-15.txt") == ("incomplete_spike", (2, 14), (7, 15))
    with pytest.raises(RouteLogError):
        parse_route_name("astar_0-0.txt")


def test_good_log(tmp_path, model):
    p = write_log(tmp_path, "spike_0-0_2-2.txt", GOOD)
    log = read_route_log(p, model.graph)
    assert log.waypoints == GOOD and log.records.shape == (3, 7)
    assert log.column("seconds").tolist() == [10.0, 11.0]
    assert log.column("seconds", include_start=True).tolist() == [0.0, 10.0, 11.0]


def test_non_literal_content_is_never_executed(tmp_path, model):
    sentinel = tmp_path / "PWNED"
    evil = f"__import__('os').system('touch {sentinel}')"
    write_log(tmp_path, "spike_0-0_2-2.txt", GOOD, second_line=evil)
    (tmp_path / "astar_0-0_2-2.txt").write_text(f"{evil}\n[[1, 2, 3, 4, 5, 6, 7]]\n")
    with pytest.warns(RouteLogWarning) as rec:
        rs = read_route_logs(tmp_path, model.graph)
    assert rs.logs == []
    assert {f for f, _ in rs.skipped} == {"spike_0-0_2-2.txt", "astar_0-0_2-2.txt"}
    assert all("not a plain Python literal" in r for _, r in rs.skipped)
    assert any("spike_0-0_2-2.txt" in str(w.message) for w in rec)
    assert not sentinel.exists()


@pytest.mark.parametrize(
    "case, waypoints, second, reason",
    [
        ("not_in_network", [(0, 0), (1, 0), (2, 0), (3, 0)], None, "no waypoint at (3, 0)"),
        ("truncated", GOOD, "[[0.0, 0, 0.0, 0, 0, 0.0, 0], [10.0, 200, 5", "truncated"),
        ("missing_second_line", GOOD, "", "second line"),
        ("not_a_list", GOOD, "{'a': 1}", "not a list"),
        ("arity", GOOD, repr([record(0, 0, 0, 0, 0, 0, 0), [1.0, 2, 3.0], record(1, 2, 3, 0, 4, 5, 6)]), "3 fields"),
        ("too_few_records", GOOD, repr([record(0, 0, 0, 0, 0, 0, 0)]), "1 records for 3 waypoints"),
        (
            "non_numeric",
            GOOD,
            repr([record(0, 0, 0, 0, 0, 0, 0), record(1, "x", 3, 0, 4, 5, 6), record(1, 2, 3, 0, 4, 5, 6)]),
            "non-numeric",
        ),
        ("non_adjacent", [(0, 0), (2, 2)], None, "is not an edge"),
        ("wrong_goal", [(0, 0), (1, 1)], None, "file name says"),
    ],
)
def test_unusable_logs_are_skipped(tmp_path, model, case, waypoints, second, reason):
    name = "spike_0-0_2-2.txt" if case not in ("not_in_network",) else "spike_0-0_3-0.txt"
    if case == "not_in_network":
        p = write_log(tmp_path, name, waypoints)
    elif case == "missing_second_line":
        p = tmp_path / name
        p.write_text(repr(waypoints) + "\n")
    else:
        p = write_log(tmp_path, name, waypoints, second_line=second)
    ok = write_log(tmp_path, "astar_0-0_2-2.txt", GOOD)
    with pytest.warns(RouteLogWarning, match=p.name):
        rs = read_route_logs(tmp_path, model.graph)
    assert [log.path for log in rs.logs] == [ok]
    assert len(rs.skipped) == 1 and rs.skipped[0][0] == p.name
    assert reason in rs.skipped[0][1]


def test_unknown_prefix_and_bad_names_are_skipped(tmp_path, model):
    write_log(tmp_path, "incomplete_spike_0-0_2-2.txt", GOOD)
    (tmp_path / "notes.txt").write_text("hello\n")
    write_log(tmp_path, "RRT_0-0_2-2.txt", GOOD)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rs = read_route_logs(tmp_path, model.graph, planners=("RRT", "astar", "spike"))
    assert [log.planner for log in rs.logs] == ["RRT"]
    assert sorted(f for f, _ in rs.skipped) == ["incomplete_spike_0-0_2-2.txt", "notes.txt"]
    assert len(caught) == 2


def test_missing_folder():
    with pytest.raises(RouteLogError, match="does not exist"):
        read_route_logs("/nonexistent/routes")
