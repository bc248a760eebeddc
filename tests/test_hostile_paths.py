"""Never destroy what a command did not create: output paths resolved, inputs and devices refused.

Each case builds a folder of the user's precious files, runs a real ``spikenav`` command line
that must refuse (or be interrupted), and compares a snapshot of the folder before and after:
nothing the user had may change or disappear, and nothing the command made may be left.
"""

from __future__ import annotations

import hashlib
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from spikenav import Model
from spikenav._util.atomic import atomic_write, remove_stale_temps, write_bytes_atomic
from spikenav._util.outpath import OutputPathError, check_output, clear_protected, make_dirs, remove_created, resolve
from spikenav.cli.main import main


def snapshot(root: Path) -> dict[str, str]:
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        if p.is_symlink():
            out[rel] = "link:" + os.readlink(p)
        elif p.is_fifo():
            out[rel] = "fifo"
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def run_cli(argv, cwd=None, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "spikenav.cli", *map(str, argv)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


def one_line_exit_2(proc):
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, err)
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.fixture()
def home(tmp_path) -> Path:
    """A user's folders: precious files, a hidden temp file of theirs, a model file."""
    for d in ("victim", "v/data", "v/other"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "victim" / "thesis.txt").write_text("years of work\n")
    (tmp_path / "victim" / ".draft.tmp").write_text("the user's own temp file\n")
    (tmp_path / "victim" / ".notes.abcd1234.tmp").write_text("looks like ours, is theirs\n")
    (tmp_path / "v" / "data" / "results.csv").write_text("1,2,3\n")
    m = Model.grid(4, 4, 5.0)
    m.layers.values = np.random.default_rng(0).uniform(1, 10, m.layers.values.shape)
    m.save(tmp_path / "m.npz")
    return tmp_path


@pytest.mark.parametrize(
    "out",
    [
        "victim/ghost/..",
        "victim",
        "victim/ghost/../",
        "./victim/./ghost/../.",
        "v/typo/../data",
        "link_to_victim",
        "link_to_victim/ghost/..",
    ],
)
def test_refused_train_leaves_existing_folders_alone(home, out):
    (home / "link_to_victim").symlink_to(home / "victim")
    before = snapshot(home)
    proc = run_cli(["train", "--world", "mars", "--trials", "1", "--out", out], cwd=home)
    assert "mars" in one_line_exit_2(proc)
    assert snapshot(home) == before  # no folder emptied, no .lock, no user .*.tmp removed


def test_refused_train_removes_exactly_the_folders_it_made(home):
    before = snapshot(home)
    proc = run_cli(["train", "--world", "mars", "--trials", "1", "--out", "victim/new/deeper/run"], cwd=home)
    one_line_exit_2(proc)
    assert snapshot(home) == before


@pytest.mark.parametrize("out,existing", [("v/typo/../data", True), ("v/fresh/run", False)])
def test_interrupted_train_keeps_what_was_there(home, out, existing):
    before = snapshot(home)
    proc = subprocess.Popen(
        [sys.executable, "-m", "spikenav.cli", "train", "--trials", "50", "--out", out],
        cwd=home,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    run = resolve(home / out)
    deadline = time.monotonic() + 60
    while not (run / ".lock").exists() and time.monotonic() < deadline:  # the run has started
        time.sleep(0.02)
    assert (run / ".lock").exists(), "train never started"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (130, 0), err
    after = snapshot(home)
    if (run / "config.json").exists():  # interrupted after the run was established: it is kept, whole
        assert {k: v for k, v in after.items() if k in before} == before
    else:
        assert after == before  # nothing of ours left: no .lock, no truth.npz, no new folder
    assert "Traceback" not in err


def test_output_that_is_an_input_is_refused(home):
    w = home
    (w / "hard.npz").hardlink_to(w / "m.npz")
    (w / "sym.npz").symlink_to(w / "m.npz")
    before = snapshot(w)
    for argv in (
        ["export-nir", "--model", "m.npz", "-o", "m.npz"],
        ["export-nir", "--model", "m.npz", "-o", "hard.npz"],
        ["export-nir", "--model", "m.npz", "-o", "sym.npz"],
        ["export-nir", "--model", "m.npz", "-o", "v/../m.npz"],
        ["import-legacy", "m.npz", "-o", "m.npz"],
        ["report", "v", "-o", "v/../v"],
    ):
        err = one_line_exit_2(run_cli(argv, cwd=w))
        assert "input" in err, (argv, err)
    assert snapshot(w) == before


@pytest.mark.parametrize("target", ["/dev/null", "fifo", "a_dir"])
def test_output_that_is_not_a_regular_file_is_refused(home, target):
    os.mkfifo(home / "fifo")
    (home / "a_dir").mkdir()
    mode = os.stat(home / target if not target.startswith("/") else target).st_mode
    before = snapshot(home)
    for argv in (["export-nir", "--model", "m.npz", "-o", target], ["bench", "--cases", "park-query", "--out", target]):
        err = one_line_exit_2(run_cli(argv, cwd=home, timeout=60))
        assert "regular file" in err, err
    assert os.stat(home / target if not target.startswith("/") else target).st_mode == mode
    assert snapshot(home) == before


def test_directory_outputs_checked_before_any_work(home):
    (home / "a_file").write_text("x")
    before = snapshot(home)
    # The SPEC does not even exist: --out is checked first.
    err = one_line_exit_2(run_cli(["sweep", "missing.toml", "--scheduler", "serial", "--out", "a_file"], cwd=home))
    assert "a_file" in err
    err = one_line_exit_2(run_cli(["demo", "--quick", "--out", "/dev/null"], cwd=home))
    assert "directory" in err
    assert snapshot(home) == before


def test_atomic_writers_refuse_non_regular_targets_and_inputs(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "dir").mkdir()
    for target in (tmp_path / "fifo", tmp_path / "dir", Path("/dev/null")):
        with pytest.raises(OutputPathError):
            write_bytes_atomic(target, b"x")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and stat.S_ISFIFO(os.stat(tmp_path / "fifo").st_mode)
    inp = tmp_path / "in.bin"
    inp.write_bytes(b"input")
    try:
        check_output(tmp_path / "out.bin", inputs=[inp])
        with pytest.raises(OutputPathError, match="input"):
            write_bytes_atomic(inp, b"clobbered")  # a writer beside the named output cannot replace an input
    finally:
        clear_protected()
    assert inp.read_bytes() == b"input"
    write_bytes_atomic(inp, b"new")  # outside a command nothing is protected
    assert inp.read_bytes() == b"new"
    # A failed write removes its temporary file and the folders it made, nothing else.
    with pytest.raises(RuntimeError):
        with atomic_write(tmp_path / "made" / "for" / "it.bin") as fh:
            fh.write(b"half")
            raise RuntimeError("killed")
    assert not (tmp_path / "made").exists()


def test_resolve_and_make_dirs(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    assert resolve(tmp_path / "real" / "ghost" / "..") == (tmp_path / "real").resolve()
    assert resolve(tmp_path / "link" / "x") == (tmp_path / "real" / "x").resolve()
    assert resolve(tmp_path / "link" / "..") == tmp_path.resolve()
    made = make_dirs(tmp_path / "a" / "b" / "c")
    assert made == [(tmp_path / n).resolve() for n in ("a", "a/b", "a/b/c")]
    (tmp_path / "a" / "b" / "keep.txt").write_text("someone else's")
    remove_created(made)
    assert (tmp_path / "a" / "b" / "keep.txt").exists() and not (tmp_path / "a" / "b" / "c").exists()
    assert make_dirs(tmp_path / "real" / "ghost" / "..") == []


def test_stale_temp_cleanup_spares_the_users_files(tmp_path):
    ours = tmp_path / ".config.json.abcd1234.tmp"
    theirs = [tmp_path / ".draft.tmp", tmp_path / ".notes.abcd1234.tmp", tmp_path / ".config.json.tmp"]
    for p in (ours, *theirs):
        p.write_text("x")
    assert remove_stale_temps(tmp_path, names=("config.json", "truth.npz")) == [ours]
    assert all(p.exists() for p in theirs)


def test_broken_pipe_is_quiet(home):
    # The reader is gone before the command prints (``spikenav plan ... | true``).
    proc = subprocess.Popen(
        [sys.executable, "-m", "spikenav.cli", "plan", "--model", "m.npz", "--start", "0,0", "--goal", "3,3", "--json"],
        cwd=home,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert err == "" and proc.returncode in (0, 141), (proc.returncode, err)


def test_api_in_process_main_clears_protection(home, capsys):
    assert main(["export-nir", "--model", str(home / "m.npz"), "-o", str(home / "m.npz")]) == 2
    write_bytes_atomic(home / "m2.npz", (home / "m.npz").read_bytes())  # no protection leaks out of main
    capsys.readouterr()
