"""Route logs with several drives (2k lines, oldest first), subfolders, and broken drive structure.

Logs are written here by the tests themselves; the figures are checked against the README's
formulas computed by hand (``test_table1.hand_metrics``) on one-drive copies of each drive.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from repro_helpers import record, write_log, write_network_pickle
from test_table1 import hand_metrics

from spikenav.cli.main import main
from spikenav.formats.authors.legacy import read_legacy_network
from spikenav.formats.authors.routes import RouteLogWarning, read_route_log, read_route_logs
from spikenav.model import import_legacy
from spikenav.paper.table1_authors import reproduce_table1

FIRST = {
    "RRT": [(0, 0), (0, 1), (1, 2), (2, 2)],
    "astar": [(0, 0), (1, 1), (2, 2)],
    "spike": [(0, 0), (1, 0), (2, 1), (2, 2)],
}
SECOND = [(0, 0), (0, 1), (1, 1), (2, 2)]


def _records(wps, rng):
    return [record(0.0, 0, 0.0, 0, 0, 0.0, 0)] + [
        record(
            float(rng.uniform(5, 20)),
            int(rng.integers(100, 400)),
            float(rng.uniform(20, 90)),
            int(rng.integers(0, 10)),
            int(rng.integers(50, 200)),
            float(rng.uniform(50, 300)),
            int(rng.integers(500, 2000)),
        )
        for _ in wps[1:]
    ]


def _drive_lines(wps, recs) -> str:
    return repr(list(wps)) + "\n" + repr(recs) + "\n"


@pytest.fixture
def net(tmp_path):
    rng = np.random.default_rng(1)
    return write_network_pickle(tmp_path / "net.pkl", 3, 3, weight=lambda r, c, r2, c2: list(1 + 9 * rng.random(6)))


def test_one_drive(tmp_path, net):
    p = write_log(tmp_path, "spike_0-0_2-2.txt", FIRST["spike"])
    log = read_route_log(p, import_legacy(net).graph)
    assert log.later == () and len(log.drives) == 1 and log.drive == 0
    assert log.waypoints == FIRST["spike"]


def test_two_drives_first_in_table_later_separately(tmp_path, net):
    rng = np.random.default_rng(2)
    routes = tmp_path / "routes"
    single = tmp_path / "single"
    routes.mkdir()
    single.mkdir()
    for prefix, wps in FIRST.items():
        recs = _records(wps, rng)
        text = _drive_lines(wps, recs)
        if prefix == "astar":  # driven twice: a second, different path between the same waypoints
            recs2 = _records(SECOND, rng)
            (single / "astar_second_0-0_2-2.txt").write_text(_drive_lines(SECOND, recs2))
            text += _drive_lines(SECOND, recs2)
        (routes / f"{prefix}_0-0_2-2.txt").write_text(text)
        (single / f"{prefix}_0-0_2-2.txt").write_text(_drive_lines(wps, recs))
    model = import_legacy(net)
    log = read_route_log(routes / "astar_0-0_2-2.txt", model.graph)
    assert [d.waypoints for d in log.drives] == [FIRST["astar"], SECOND] and log.later[0].drive == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        t = reproduce_table1(model, routes)
    raw = read_legacy_network(net)
    for key, prefix in (("rrtstar", "RRT"), ("astar", "astar"), ("swp", "spike")):
        want = hand_metrics(single / f"{prefix}_0-0_2-2.txt", raw)
        for m, v in want.items():
            assert t[key][m] == pytest.approx(v, rel=1e-12), (key, m)
    rep = t["_meta"]["repeats"]
    assert rep["n_routes_with_repeats"] == 1 and rep["n_logs_with_repeats"] == 1
    assert rep["logs"] == [{"file": "astar_0-0_2-2.txt", "planner": "astar", "later_drives": 1}]
    later = hand_metrics(single / "astar_second_0-0_2-2.txt", raw)
    assert rep["later_drives"]["astar"]["n_drives"] == 1
    for m, v in later.items():
        assert rep["later_drives"]["astar"][m] == pytest.approx(v, rel=1e-12)
    assert rep["later_drives"]["swp"]["n_drives"] == 0 and rep["later_drives"]["swp"]["length_m"] is None
    # what a user reads
    assert main(["reproduce", "table1", "--network", str(net), "--routes", str(routes)]) == 0


@pytest.mark.parametrize(
    "case, text, reason",
    [
        ("odd", _drive_lines(FIRST["spike"], [[0.0] * 7] * 4) + repr(SECOND) + "\n", "odd"),
        ("empty", "", "empty"),
        ("blank", "\n \n", "empty"),
        ("drive_not_a_list", _drive_lines(FIRST["spike"], [[0.0] * 7] * 4) + repr(SECOND) + "\n{'x': 1}\n", "drive 2"),
        (
            "second_other_goal",
            _drive_lines(FIRST["spike"], [[0.0] * 7] * 4) + _drive_lines([(0, 0), (1, 1)], [[0.0] * 7] * 2),
            "file name says (2, 2)",
        ),
        (
            "second_other_start",
            _drive_lines(FIRST["spike"], [[0.0] * 7] * 4) + _drive_lines([(1, 1), (2, 2)], [[0.0] * 7] * 2),
            "file name says (0, 0)",
        ),
    ],
)
def test_bad_drive_structure_is_one_warning_and_skipped(tmp_path, net, case, text, reason):
    (tmp_path / "spike_0-0_2-2.txt").write_text(text)
    ok = write_log(tmp_path, "astar_0-0_2-2.txt", FIRST["astar"])
    with pytest.warns(RouteLogWarning) as rec:
        rs = read_route_logs(tmp_path, import_legacy(net).graph)
    assert [log.path for log in rs.logs] == [ok]
    assert [f for f, _ in rs.skipped] == ["spike_0-0_2-2.txt"] and reason in rs.skipped[0][1]
    msgs = [str(w.message) for w in rec if issubclass(w.category, RouteLogWarning)]
    assert len(msgs) == 1 and "\n" not in msgs[0] and "spike_0-0_2-2.txt" in msgs[0]


def test_bad_drive_on_the_command_line_is_one_line(tmp_path, net, capsys):
    routes = tmp_path / "routes"
    routes.mkdir()
    for prefix, wps in FIRST.items():
        write_log(routes, f"{prefix}_0-0_2-2.txt", wps)
    (routes / "spike_0-0_1-1.txt").write_text(repr([(0, 0), (1, 1)]) + "\n" + repr([[0.0] * 7] * 2) + "\n[(0, 0)]\n")
    assert main(["reproduce", "table1", "--network", str(net), "--routes", str(routes), "--json"]) == 0
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err and cap.err.count("\n") == 1 and "spike_0-0_1-1.txt" in cap.err
    assert "odd" in cap.err and json.loads(cap.out)["swp"]["n"] == 1


def test_subfolders_are_not_routes(tmp_path, net, capsys):
    routes = tmp_path / "routes"
    for sub in ("INCOMPLETE", "too_short"):
        (routes / sub).mkdir(parents=True)
    for prefix, wps in FIRST.items():
        write_log(routes, f"{prefix}_0-0_2-2.txt", wps)
        # the same pair set aside in a subfolder would be a duplicate if it were read
        write_log(routes / "INCOMPLETE", f"{prefix}_0-0_2-2.txt", wps)
    write_log(routes / "too_short", "spike_0-0_1-1.txt", [(0, 0), (1, 1)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rs = read_route_logs(routes, import_legacy(net).graph)
    assert rs.ignored_dirs == ["INCOMPLETE", "too_short"] and rs.skipped == [] and len(rs.logs) == 3
    assert main(["reproduce", "table1", "--network", str(net), "--routes", str(routes)]) == 0
    cap = capsys.readouterr()
    note = [ln for ln in cap.err.splitlines() if "subfolder" in ln]
    assert len(note) == 1 and "INCOMPLETE/" in note[0] and "too_short/" in note[0] and "not routes" in note[0]
    assert "Table I: 1 route" in cap.out
