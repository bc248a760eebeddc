"""Bad input, command by command: one line on stderr, exit code 2, nothing written, nothing lost.

Every case runs a real ``spikenav`` command line against a folder of deliberately broken
inputs. Besides the exit code and the one-line message, each case snapshots the whole folder
(names, sizes and bytes of every file) before and after: a failing command must leave no
partial output behind and must not overwrite anything. Inputs that could make a careless
reader block (FIFOs) run in a subprocess under a timeout, so a hang fails the test instead of
stalling the suite.

The Python API raises typed exceptions (under :class:`spikenav.SpikenavError`) for the same
cases; ``test_api_raises_typed_errors`` checks those.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import spikenav
from spikenav import Model
from spikenav.cli.main import main
from spikenav.formats.modelfile import dumps

ALDRICH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "aldrich"

MARKER = Path("/tmp/spikenav_bad_input_pwned")


class _Evil:
    """A pickle whose loading would run a shell command creating MARKER."""

    def __reduce__(self):
        return (os.system, (f"touch {MARKER}",))


def _rezip(src: bytes, replace: dict[str, bytes]) -> bytes:
    """The model zip ``src`` with some members' bytes replaced."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(src)) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info, replace.get(info.filename, zin.read(info.filename)))
    return out.getvalue()


def _model_with_values(model: Model, index: int, value: float) -> bytes:
    """Model bytes with one layer value forced (bypassing the checks a Model applies)."""
    m = model.copy()
    with m.layers.edit() as values:
        values[0, index] = value
    return dumps(m)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """A folder of good and broken inputs; the cases below refer to its files by name."""
    w = tmp_path_factory.mktemp("bad_input")
    good = Model.grid(6, 6, 5.0, removed=[(2, 2)])
    good.layers.values = np.random.default_rng(1).uniform(1, 10, good.layers.values.shape)
    good.save(w / "good.npz")
    raw = (w / "good.npz").read_bytes()
    # Two islands: column 2 removed entirely.
    Model.grid(5, 5, 5.0, removed=[(r, 2) for r in range(5)]).save(w / "disconnected.npz")
    # An empty graph, written without the checks a WaypointGraph applies.
    empty = SimpleNamespace(
        graph=SimpleNamespace(
            rowcol=np.zeros((0, 2), np.int64),
            xy=np.zeros((0, 2)),
            indptr=np.zeros(1, np.int64),
            indices=np.zeros(0, np.int64),
            latlon=None,
            shape=(0, 0),
            origin=None,
        ),
        layers=SimpleNamespace(values=np.zeros((4, 0)), names=("current", "obstacle", "slope", "blocked")),
        meta={},
    )
    (w / "empty.npz").write_bytes(dumps(empty))
    for name, value in {"nan": np.nan, "inf": np.inf, "above": 11.0, "below": 0.0, "negative": -5.0}.items():
        (w / f"{name}.npz").write_bytes(_model_with_values(good, 3, value))
    (w / "truncated.npz").write_bytes(raw[: len(raw) // 2])
    flipped = bytearray(raw)
    for i in range(len(raw) // 3, len(raw) // 3 + 64):
        flipped[i] ^= 0xFF
    (w / "corrupt.npz").write_bytes(bytes(flipped))
    meta = json.loads(zipfile.ZipFile(io.BytesIO(raw)).read("meta.json"))
    (w / "version.npz").write_bytes(_rezip(raw, {"meta.json": json.dumps({**meta, "version": 99}).encode()}))
    (w / "format.npz").write_bytes(_rezip(raw, {"meta.json": json.dumps({**meta, "format": "other"}).encode()}))
    (w / "meta_not_utf8.npz").write_bytes(_rezip(raw, {"meta.json": b"\xff\xfe{\x00"}))
    (w / "meta_list.npz").write_bytes(_rezip(raw, {"meta.json": b"[1, 2]"}))
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.ones((2, 5)), allow_pickle=False)
    (w / "layer_shape.npz").write_bytes(_rezip(raw, {"layers.npy": buf.getvalue()}))
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.array([_Evil()], dtype=object), allow_pickle=True)
    (w / "object_array.npz").write_bytes(_rezip(raw, {"layers.npy": buf.getvalue()}))
    (w / "pickle.npz").write_bytes(pickle.dumps(_Evil()))
    (w / "text.npz").write_text("this is not a model\n")
    (w / "zero_bytes.npz").write_bytes(b"")
    (w / "a_directory.npz").mkdir()
    os.mkfifo(w / "fifo.npz")
    # Authors'-format pickles that must be refused.
    (w / "evil.pkl").write_bytes(pickle.dumps(_Evil()))
    (w / "evil_nested.pkl").write_bytes(pickle.dumps([[17, 17], 6, {}, [_Evil()]]))
    (w / "truncated.pkl").write_bytes(pickle.dumps([[17, 17], 6, {}, [[0, 1, {}]]])[:15])
    (w / "text.pkl").write_text("not a pickle")
    (w / "wrong_shape.pkl").write_bytes(pickle.dumps({"not": "a network"}))
    os.mkfifo(w / "fifo.pkl")
    # Route logs no reader may trust.
    routes = w / "bad_routes"
    routes.mkdir()
    (routes / "spike_0-0_2-2.txt").write_bytes(b"\xff\xfe[(0, 0)]\n[]\n")  # not UTF-8
    (routes / "astar_0-0_2-2.txt").write_text(f"__import__('os').system('touch {MARKER}')\n[]\n")  # code
    (routes / "RRT_0-0_2-2.txt").write_text("[" * 5000 + "]" * 5000 + "\n[]\n")  # absurd nesting
    (routes / "spike_0-1_2-2.txt").write_text("[(0, 1), (2, 2)]\n[[" + "9" * 100_000 + ", 0, 0, 0, 0, 0, 0]]\n")
    (routes / "spike_0-2_2-2.txt").write_text("[(0, 2)] " + " " * (2 << 20) + "\n[]\n")  # over the size limit
    (routes / "spike_1-0_2-2.txt").write_text("[(1, 0), (2, 2)]\n[[0, 0, 0, 0, 0, 0, 0], [1, 2, 3")  # truncated
    os.mkfifo(routes / "spike_1-1_2-2.txt")
    (w / "empty_dir").mkdir()
    ok = '[sweep]\nexperiments = ["table2"]\ntrials = [2]\nseed = [0]\n'
    (w / "ok.toml").write_text(ok)
    (w / "bad.toml").write_text("[sweep\nexperiments = [")
    (w / "unknown_axis.toml").write_text(ok + "colour = [1]\n")
    (w / "empty_axis.toml").write_text('[sweep]\nexperiments = ["table2"]\nseed = []\n')
    (w / "absurd.toml").write_text('[sweep]\nexperiments = ["table2"]\ntrials = [1000000000000]\n')
    (w / "not_utf8.toml").write_bytes(b'[sweep]\nexperiments = ["\xff\xfe"]\n')
    (w / "a_file").write_text("a file, not a folder\n")
    # A finished one-trial run, for the commands that read or extend runs.
    assert main(["train", "--out", str(w / "run"), "--trials", "1", "--seed", "0", "--json"]) == 0
    shutil.copytree(w / "run", w / "run_corrupt_store")
    (w / "run_corrupt_store" / "trials.sqlite").write_bytes(b"SQLite format 3\x00" + b"\x13" * 4000)
    shutil.copytree(w / "run", w / "run_bad_config")
    (w / "run_bad_config" / "config.json").write_text("{not json")
    # Existing outputs a failing command must leave alone.
    (w / "existing_output.npz").write_bytes(b"precious bytes")
    (w / "existing_output.nir").write_bytes(b"precious bytes")
    if MARKER.exists():
        MARKER.unlink()
    return w


def snapshot(root: Path) -> dict[str, str]:
    """Every path under ``root`` with a digest of its bytes (folders and FIFOs by kind)."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        if p.is_fifo():
            out[rel] = "fifo"
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def need(w: Path, argv: list[str]) -> list[str]:
    """Substitute ``{w}`` (the work folder) and ``{shared}`` (the authors' data; skip if absent)."""
    text = " ".join(argv)
    if "{shared}" in text and not ALDRICH.exists():
        pytest.skip(f"../shared not present ({ALDRICH} missing): this case reads the authors' network")
    return [a.replace("{w}", str(w)).replace("{shared}", str(ALDRICH)) for a in argv]


PLAN = ["plan", "--start", "0,0", "--goal", "3,3", "--model"]
BROKEN_MODELS = [
    "truncated",
    "corrupt",
    "version",
    "format",
    "meta_not_utf8",
    "meta_list",
    "layer_shape",
    "object_array",
    "pickle",
    "text",
    "zero_bytes",
    "a_directory",
    "nan",
    "inf",
    "above",
    "below",
    "negative",
    "empty",
    "missing",
]

# (id, argv, a word the message must contain)
CASES = [
    *[(f"plan-model-{name}", PLAN + [f"{{w}}/{name}.npz"], "") for name in BROKEN_MODELS],
    (
        "plan-unknown-layer",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--layers", "current,nope"],
        "nope",
    ),
    (
        "plan-no-layers",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--layers", ","],
        "layer",
    ),
    (
        "plan-layer-twice",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--layers", "slope,slope"],
        "twice",
    ),
    ("plan-start-outside", ["plan", "--model", "{w}/good.npz", "--start", "9,9", "--goal", "3,3"], "(9, 9)"),
    ("plan-start-negative", ["plan", "--model", "{w}/good.npz", "--start=-1,0", "--goal", "3,3"], "waypoint"),
    ("plan-goal-removed", ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "2,2"], "(2, 2)"),
    ("plan-start-is-goal", ["plan", "--model", "{w}/good.npz", "--start", "3,3", "--goal", "3,3"], "same"),
    ("plan-unreachable", ["plan", "--model", "{w}/disconnected.npz", "--start", "0,0", "--goal", "4,4"], "no path"),
    (
        "plan-unreachable-rrt",
        ["plan", "--model", "{w}/disconnected.npz", "--start", "0,0", "--goal", "4,4", "--planner", "rrtstar"],
        "no path",
    ),
    (
        "plan-unreachable-astar",
        ["plan", "--model", "{w}/disconnected.npz", "--start", "0,0", "--goal", "4,4", "--planner", "astar"],
        "no path",
    ),
    ("plan-bad-cell", ["plan", "--model", "{w}/good.npz", "--start", "a,b", "--goal", "3,3"], "ROW,COL"),
    (
        "plan-delay-resolution-0",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--delay-resolution", "0"],
        "resolution",
    ),
    (
        "plan-delay-resolution-absurd",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--delay-resolution", "1000000000"],
        "resolution",
    ),
    (
        "plan-unknown-planner",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--planner", "teleport"],
        "teleport",
    ),
    (
        "plan-unknown-readout",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--readout", "psychic"],
        "psychic",
    ),
    ("evaluate-missing", ["evaluate", "--model", "{w}/missing.npz"], "missing.npz"),
    ("evaluate-empty-graph", ["evaluate", "--model", "{w}/empty.npz"], "empty"),
    ("evaluate-nan", ["evaluate", "--model", "{w}/nan.npz"], "finite"),
    ("evaluate-unknown-planner", ["evaluate", "--model", "{w}/good.npz", "--planners", "swp,teleport"], "teleport"),
    ("evaluate-distance-0", ["evaluate", "--model", "{w}/good.npz", "--min-grid-distance", "0"], "between"),
    ("evaluate-no-pairs", ["evaluate", "--model", "{w}/good.npz", "--min-grid-distance", "1000"], "no pair"),
    ("export-bad-model", ["export", "--model", "{w}/corrupt.npz", "-o", "{w}/new.nir"], "corrupt.npz"),
    ("export-unknown-layer", ["export", "--model", "{w}/good.npz", "--layers", "nope", "-o", "{w}/new.nir"], "nope"),
    ("export-bad-dt", ["export", "--model", "{w}/good.npz", "--dt", "nan", "-o", "{w}/new.nir"], "dt"),
    ("export-keeps-existing", ["export", "--model", "{w}/nan.npz", "-o", "{w}/existing_output.nir"], "finite"),
    ("export-out-is-dir", ["export", "--model", "{w}/good.npz", "-o", "{w}/empty_dir"], ""),
    ("import-missing", ["import-legacy", "{w}/missing.pkl", "-o", "{w}/new.npz"], "missing.pkl"),
    ("import-evil", ["import-legacy", "{w}/evil.pkl", "-o", "{w}/new.npz"], "refusing"),
    ("import-evil-nested", ["import-legacy", "{w}/evil_nested.pkl", "-o", "{w}/new.npz"], "refusing"),
    ("import-truncated", ["import-legacy", "{w}/truncated.pkl", "-o", "{w}/new.npz"], ""),
    ("import-text", ["import-legacy", "{w}/text.pkl", "-o", "{w}/new.npz"], ""),
    ("import-wrong-shape", ["import-legacy", "{w}/wrong_shape.pkl", "-o", "{w}/new.npz"], ""),
    ("import-model-not-pickle", ["import-legacy", "{w}/good.npz", "-o", "{w}/new.npz"], ""),
    ("import-keeps-existing", ["import-legacy", "{w}/evil.pkl", "-o", "{w}/existing_output.npz"], "refusing"),
    ("train-negative-trials", ["train", "--out", "{w}/new_run", "--trials=-1"], "trials"),
    ("train-zero-trials", ["train", "--out", "{w}/new_run", "--trials", "0"], "trials"),
    ("train-absurd-trials", ["train", "--out", "{w}/new_run", "--trials", "1000000000000"], "trials"),
    ("train-text-trials", ["train", "--out", "{w}/new_run", "--trials", "many"], "trials"),
    ("train-negative-seed", ["train", "--out", "{w}/new_run", "--trials", "1", "--seed=-1"], "seed"),
    ("train-unknown-world", ["train", "--out", "{w}/new_run", "--trials", "1", "--world", "mars"], "mars"),
    ("train-existing-run", ["train", "--out", "{w}/run", "--trials", "1"], "--resume"),
    ("train-resume-other-seed", ["train", "--out", "{w}/run", "--resume", "--seed", "5"], "seed"),
    ("train-resume-fewer-trials", ["train", "--out", "{w}/run_bad_config", "--resume"], "config"),
    ("train-resume-corrupt-store", ["train", "--out", "{w}/run_corrupt_store", "--resume", "--trials", "2"], "store"),
    ("train-out-is-file", ["train", "--out", "{w}/a_file", "--trials", "1"], ""),
    ("routes-missing-run", ["routes", "--run", "{w}/missing_run"], "missing_run"),
    ("routes-zero", ["routes", "--run", "{w}/run", "--routes", "0"], "routes"),
    ("routes-absurd", ["routes", "--run", "{w}/run", "--routes", "100000000000"], "routes"),
    ("report-missing-run", ["report", "{w}/missing_run", "-o", "{w}/new_report"], "missing_run"),
    ("report-not-a-run", ["report", "{w}/empty_dir", "-o", "{w}/new_report"], "empty_dir"),
    ("report-out-is-file", ["report", "{w}/run", "-o", "{w}/a_file"], "a_file"),
    ("report-corrupt-store", ["report", "{w}/run_corrupt_store", "-o", "{w}/new_report"], ""),
    ("demo-zero-trials", ["demo", "--out", "{w}/new_demo", "--trials", "0"], "trials"),
    ("demo-absurd-trials", ["demo", "--out", "{w}/new_demo", "--trials", "99999999999"], "trials"),
    ("demo-negative-seed", ["demo", "--out", "{w}/new_demo", "--seed=-3"], "seed"),
    ("reproduce-table2-missing", ["reproduce", "table2", "--network", "{w}/missing.pkl"], "missing.pkl"),
    ("reproduce-table2-evil", ["reproduce", "table2", "--network", "{w}/evil.pkl"], "refusing"),
    (
        "reproduce-table2-resolution",
        ["reproduce", "table2", "--network", "{w}/evil.pkl", "--delay-resolution", "0"],
        "resolution",
    ),
    ("reproduce-table2-rrt-seeds", ["reproduce", "table2", "--network", "{w}/evil.pkl", "--rrt-seeds", "0"], "seeds"),
    (
        "reproduce-table1-missing-routes",
        ["reproduce", "table1", "--network", "{shared}/fixed_wgts.pkl", "--routes", "{w}/missing_dir"],
        "missing_dir",
    ),
    (
        "reproduce-table1-hostile-logs",
        ["reproduce", "table1", "--network", "{shared}/fixed_wgts.pkl", "--routes", "{w}/bad_routes"],
        "route",
    ),
    (
        "reproduce-table1-empty-dir",
        ["reproduce", "table1", "--network", "{shared}/fixed_wgts.pkl", "--routes", "{w}/empty_dir"],
        "route",
    ),
    ("reproduce-learning-missing", ["reproduce", "learning", "--checkpoints", "{w}/missing_dir"], "missing_dir"),
    ("reproduce-learning-empty", ["reproduce", "learning", "--checkpoints", "{w}/empty_dir"], ""),
    (
        "reproduce-adaptation-evil",
        ["reproduce", "adaptation", "--before", "{w}/evil.pkl", "--after", "{w}/evil.pkl"],
        "refusing",
    ),
    (
        "plan-unknown-backend",
        ["plan", "--model", "{w}/good.npz", "--start", "0,0", "--goal", "3,3", "--backend", "abacus"],
        "abacus",
    ),
    ("export-nir-bad-model", ["export-nir", "--model", "{w}/version.npz", "-o", "{w}/new.nir"], "version"),
    (
        "export-nir-unknown-layer",
        ["export-nir", "--model", "{w}/good.npz", "--layers", "nope", "-o", "{w}/new.nir"],
        "nope",
    ),
    ("neurocost-missing", ["neurocost", "--model", "{w}/missing.npz"], "missing"),
    ("neurocost-empty", ["neurocost", "--model", "{w}/empty.npz"], "empty"),
    (
        "train-bad-faults",
        ["train", "--out", "{w}/new_run", "--trials", "1", "--faults", "gps_dropout=lots"],
        "gps_dropout",
    ),
    ("train-unknown-fault", ["train", "--out", "{w}/new_run", "--trials", "1", "--faults", "gremlins=0.5"], "gremlins"),
    ("evaluate-grid-tiny", ["evaluate", "--grid", "1", "--scheduler", "serial"], "grid"),
    ("evaluate-grid-absurd", ["evaluate", "--grid", "100000", "--scheduler", "serial"], "grid"),
    ("evaluate-exhaustive-bad-model", ["evaluate", "--model", "{w}/nan.npz", "--scheduler", "serial"], "finite"),
    (
        "evaluate-exhaustive-astar",
        ["evaluate", "--model", "{w}/good.npz", "--scheduler", "serial", "--planners", "astar"],
        "astar",
    ),
    ("evaluate-workers-0", ["evaluate", "--grid", "10", "--scheduler", "local", "--workers", "0"], "workers"),
    (
        "sweep-missing-spec",
        ["sweep", "{w}/missing.toml", "--scheduler", "serial", "--out", "{w}/new_sweep"],
        "missing.toml",
    ),
    ("sweep-bad-toml", ["sweep", "{w}/bad.toml", "--scheduler", "serial", "--out", "{w}/new_sweep"], "bad.toml"),
    (
        "sweep-unknown-axis",
        ["sweep", "{w}/unknown_axis.toml", "--scheduler", "serial", "--out", "{w}/new_sweep"],
        "colour",
    ),
    ("sweep-empty-axis", ["sweep", "{w}/empty_axis.toml", "--scheduler", "serial", "--out", "{w}/new_sweep"], "seed"),
    ("sweep-absurd-trials", ["sweep", "{w}/absurd.toml", "--scheduler", "serial", "--out", "{w}/new_sweep"], "trials"),
    ("sweep-not-utf8", ["sweep", "{w}/not_utf8.toml", "--scheduler", "serial", "--out", "{w}/new_sweep"], ""),
    ("sweep-out-is-a-run", ["sweep", "{w}/ok.toml", "--scheduler", "serial", "--out", "{w}/run"], "run"),
    ("sweep-workers-0", ["sweep", "{w}/ok.toml", "--workers", "0", "--out", "{w}/new_sweep"], "workers"),
    ("bench-unknown-case", ["bench", "--cases", "warp-drive"], "warp-drive"),
    ("unknown-command", ["fly"], "fly"),
]


@pytest.mark.parametrize("argv,needle", [pytest.param(a, n, id=i) for i, a, n in CASES])
def test_bad_input_one_line_exit_2_nothing_written(argv, needle, workdir, capsys):
    argv = need(workdir, argv)
    before = snapshot(workdir)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert code == 2, f"exit {code}; stderr: {err!r}"
    assert err and len(err.splitlines()) == 1, f"not one line: {err!r}"
    assert "Traceback" not in err and "error" in err
    assert needle in err, f"{needle!r} not named in {err!r}"
    assert snapshot(workdir) == before, "a failing command changed files"
    assert not MARKER.exists(), "a hostile input ran code"


@pytest.mark.parametrize(
    "argv",
    [
        pytest.param(PLAN + ["{w}/fifo.npz"], id="plan-model-fifo"),
        pytest.param(["import-legacy", "{w}/fifo.pkl", "-o", "{w}/new.npz"], id="import-fifo"),
        pytest.param(["reproduce", "table2", "--network", "{w}/fifo.pkl"], id="reproduce-fifo"),
        pytest.param(
            ["reproduce", "table1", "--network", "{shared}/fixed_wgts.pkl", "--routes", "{w}/bad_routes"],
            id="routes-with-fifo-log",
        ),
    ],
)
def test_inputs_that_could_block_never_hang(argv, workdir):
    argv = need(workdir, argv)
    before = snapshot(workdir)
    proc = subprocess.run([sys.executable, "-m", "spikenav.cli", *argv], capture_output=True, text=True, timeout=120)
    err = proc.stderr.strip()
    assert proc.returncode == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert snapshot(workdir) == before


def test_api_never_blocks_on_a_fifo(workdir):
    # In a subprocess under a timeout: a regression must fail the test, not stall the suite.
    code = (
        "import sys, spikenav\n"
        "from spikenav.core.errors import SpikenavError\n"
        "for f, call in ((sys.argv[1], spikenav.load), (sys.argv[2], spikenav.import_legacy)):\n"
        "    try:\n"
        "        call(f)\n"
        "    except SpikenavError as exc:\n"
        "        print(type(exc).__name__)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(workdir / "fifo.npz"), str(workdir / "fifo.pkl")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["ModelFileError", "LegacyFormatError"]


def test_api_raises_typed_errors(workdir):
    from spikenav.core.errors import LegacyFormatError, ModelFileError, NoPathError, QueryError, SpikenavError
    from spikenav.core.graph import GraphError
    from spikenav.core.layers import LayerError
    from spikenav.formats.authors.routes import RouteLogError, read_route_log

    for name in BROKEN_MODELS:
        with pytest.raises(ModelFileError):
            spikenav.load(workdir / f"{name}.npz")
    m = spikenav.load(workdir / "good.npz")
    cases = [
        (GraphError, lambda: m.plan((9, 9), (0, 0))),
        (GraphError, lambda: m.plan((0, 0), (2, 2))),
        (QueryError, lambda: m.plan((3, 3), (3, 3))),
        (QueryError, lambda: m.plan(7, 7)),
        (LayerError, lambda: m.plan((0, 0), (3, 3), layers=["nope"])),
        (LayerError, lambda: m.plan((0, 0), (3, 3), delay_resolution=0)),
        (LayerError, lambda: m.plan((0, 0), (3, 3), delay_resolution=2.5)),
        (NoPathError, lambda: spikenav.load(workdir / "disconnected.npz").plan((0, 0), (4, 4))),
        (GraphError, lambda: Model.grid(0, 0)),
        (LegacyFormatError, lambda: spikenav.import_legacy(workdir / "evil.pkl")),
    ]
    for exc_type, call in cases:
        with pytest.raises(exc_type) as info:
            call()
        assert isinstance(info.value, SpikenavError)
    # Learned values that went bad in memory are caught before they reach a delay.
    broken = m.copy()
    with broken.layers.edit() as values:
        values[1, 0] = np.nan
    with pytest.raises(LayerError):
        broken.plan((0, 0), (3, 3))
    for log in sorted((workdir / "bad_routes").iterdir()):
        if log.is_fifo():
            continue
        with pytest.raises(RouteLogError):
            read_route_log(log)
    assert not MARKER.exists()


def test_train_config_refuses_absurd_settings(tmp_path):
    from spikenav.learning.agent import RunError, TrainConfig, train

    for bad in (
        dict(trials=0),
        dict(trials=10**9),
        dict(trials=2.5),
        dict(seed=-1),
        dict(delta=0.0),
        dict(delta=1.5),
        dict(tau=float("inf")),
        dict(tau=0.0),
        dict(calibration_drives=1),
    ):
        with pytest.raises(RunError):
            train(tmp_path / "run", TrainConfig(**{**dict(trials=1), **bad}))
        assert not (tmp_path / "run").exists()
