"""Serial sweeps: the results store, resume after an interruption, refusals, the CLI, the report."""

from __future__ import annotations

import json
import math
import sqlite3

import numpy as np
import pytest
from scipy import stats as sps

from spikenav.cli.main import main
from spikenav.sweep import SweepError, SweepStore, SweepStoreError, parse_spec, run_sweep

from .conftest import SMALL_SPEC


def run_ids(out):
    with SweepStore(out / "results.sqlite") as store:
        return {c["key"]: c["run_id"] for c in store.cells()}, store.runs()


def test_interrupted_serial_sweep_resumes_only_the_missing_cells(small_spec, serial_reference, tmp_path):
    out = tmp_path / "sweep"
    first = run_sweep(small_spec, out, scheduler="serial", stop_after=1)
    assert first.interrupted and len(first.cells) == 1 and first.ran == [small_spec.cells()[0].key]
    second = run_sweep(small_spec, out, scheduler="serial", resume=True)
    keys = [c.key for c in small_spec.cells()]
    assert second.ran == keys[1:] and second.skipped == 1 and not second.interrupted
    ids, runs = run_ids(out)
    assert ids == {keys[0]: 1, keys[1]: 2, keys[2]: 2, keys[3]: 2}
    assert [(r["planned"], r["finished_at"] is None) for r in runs] == [(4, True), (3, False)]
    assert second.to_dict() == serial_reference
    # resuming a finished sweep runs nothing
    third = run_sweep(small_spec, out, scheduler="serial", resume=True)
    assert third.ran == [] and third.to_dict() == serial_reference


def test_existing_sweep_without_resume_is_refused_and_untouched(small_spec, tmp_path):
    out = tmp_path / "sweep"
    run_sweep(small_spec, out, scheduler="serial", stop_after=1)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(SweepError, match="already holds a sweep"):
        run_sweep(small_spec, out, scheduler="serial")
    other = parse_spec(SMALL_SPEC.replace("tau = [10, 25]", "tau = [10, 30]"))
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(other, out, scheduler="serial", resume=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_out_must_be_a_new_or_sweep_directory(small_spec, tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(SweepError, match="is a file"):
        run_sweep(small_spec, tmp_path / "file", scheduler="serial")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(SweepError, match="not empty"):
        run_sweep(small_spec, tmp_path / "busy", scheduler="serial")
    assert (tmp_path / "busy" / "notes.txt").read_text() == "mine"


def test_store_refuses_foreign_files(tmp_path):
    db = sqlite3.connect(tmp_path / "x.sqlite")
    db.executescript(
        "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT); INSERT INTO meta VALUES ('format', 'other');"
    )
    db.commit()
    db.close()
    with pytest.raises(SweepStoreError, match="not spikenav-sweep"):
        SweepStore(tmp_path / "x.sqlite")
    (tmp_path / "junk.sqlite").write_bytes(b"not a database at all" * 100)
    with pytest.raises(SweepStoreError, match="not a sweep results store"):
        SweepStore(tmp_path / "junk.sqlite")


def test_cell_parameters_reach_the_experiments(serial_reference):
    cells = serial_reference["cells"]
    for c in cells:
        r = c["results"]
        assert r["training"]["trials"] == 4
        assert set(r["table2"]) == {"swp", "astar", "naive", "dijkstra", "_meta"}  # dijkstra always added
        assert set(r["table1"]) == {"swp", "astar", "naive"} and r["table1"]["swp"]["n"] == 2
        assert len(r["adaptation"]["avoids_obstacle"]) == 3
        # the optimum is never beaten on the map it optimises
        assert (
            r["table2"]["dijkstra"]["normalized_cost"]
            <= min(r["table2"][p]["normalized_cost"] for p in ("swp", "astar", "naive")) + 1e-9
        )
    # tau changes learning, the seed changes the world: all four cells differ
    assert len({json.dumps(c["results"]["training"]) for c in cells}) == 4
    # no wall times in results: they would differ between runs
    assert "seconds" not in json.dumps(cells)


def test_cli_resume_prints_stable_json_and_writes_the_report(small_spec, serial_reference, tmp_path, capsys):
    out = tmp_path / "sweep"
    run_sweep(small_spec, out, scheduler="serial", stop_after=3)
    code = main(["sweep", str(out / "spec.toml"), "--scheduler", "serial", "--out", str(out), "--resume", "--json"])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(json.dumps(serial_reference))
    assert list(printed["cells"][0]["params"]) == ["trials", "seed", "tau", "grid", "planners"]
    html = (out / "report.html").read_text()
    assert "95% t confidence interval" in html and "Across tau" in html
    assert len(list((out / "figures").glob("*.png"))) >= 4


def test_report_command_summarises_a_sweep_directory(small_spec, tmp_path, capsys):
    out = tmp_path / "sweep"
    run_sweep(small_spec, out, scheduler="serial", stop_after=2)  # an unfinished sweep: 2 of 4 cells
    assert main(["report", str(out), "-o", str(tmp_path / "rep"), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert (printed["cells"], printed["total"]) == (2, 4)
    html = (tmp_path / "rep" / "report.html").read_text()
    assert "95% t confidence interval" in html and "Across tau" in html
    assert len(list((tmp_path / "rep" / "figures").glob("*.png"))) >= 4


def test_cli_errors_exit_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep]\nexperiments = ['table2']\nseed = []\n")
    good = tmp_path / "good.toml"
    good.write_text(SMALL_SPEC)
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "spec.toml").write_text(SMALL_SPEC)
    for argv in (
        ["sweep", str(bad), "--scheduler", "serial", "--out", str(tmp_path / "o")],
        ["sweep", str(tmp_path / "nope.toml"), "--scheduler", "serial"],
        ["sweep", str(good), "--scheduler", "smoke signals", "--out", str(tmp_path / "o")],
        ["sweep", str(good), "--scheduler", "serial", "--workers", "0", "--out", str(tmp_path / "o")],
        ["sweep", str(good), "--scheduler", "serial", "--out", str(tmp_path / "taken")],
    ):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse refuses --workers 0 itself
            code = exc.code
        assert code == 2
        err = capsys.readouterr().err
        assert err.startswith("spikenav sweep: error:") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()
    assert (tmp_path / "taken" / "spec.toml").read_text() == SMALL_SPEC


def test_summary_intervals_are_student_t_over_seeds(serial_reference):
    from spikenav.report.sweep import summarize

    cells = serial_reference["cells"]
    groups = summarize(cells, ["trials", "seed", "tau", "grid", "planners"])
    assert len(groups) == 2  # tau 10 and tau 25; seeds are the replicates
    for g in groups:
        vals = [
            c["results"]["table2"]["swp"]["normalized_cost"] for c in cells if c["params"]["tau"] == g["params"]["tau"]
        ]
        lo, hi = sps.t.interval(0.95, len(vals) - 1, loc=np.mean(vals), scale=sps.sem(vals))
        ci = g["metrics"]["table2/swp/normalized_cost"]
        assert ci["n"] == 2 and ci["mean"] == pytest.approx(np.mean(vals))
        assert (ci["low"], ci["high"]) == pytest.approx((lo, hi))
        assert math.isfinite(ci["low"])
