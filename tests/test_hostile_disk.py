"""A full disk (and a read-only one) is one line and exit 2, with no temporary file left behind.

A small tmpfs is mounted for the test (CI runs as root); the outputs are written into it with
the file system full, nearly full, or remounted read-only. Each command runs in a child
process so a crash inside a library (HDF5 segfaulted on a full disk) fails the test.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spikenav import Model


@pytest.fixture()
def tmpfs(tmp_path):
    mnt = tmp_path / "small_disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root (CI runs as root)")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def fill(mnt: Path, leave: int) -> None:
    """Fill the file system until about ``leave`` bytes are free."""
    filler = mnt / "filler"
    with open(filler, "ab") as fh:
        while True:
            free = os.statvfs(mnt).f_bavail * os.statvfs(mnt).f_frsize
            if free <= leave:
                break
            try:
                fh.write(b"\0" * min(4096, free - leave if free - leave > 0 else 1))
                fh.flush()
            except OSError:
                break


def spikenav(*argv, cwd):
    return subprocess.run(
        [sys.executable, "-m", "spikenav.cli", *map(str, argv)], capture_output=True, text=True, cwd=cwd, timeout=300
    )


@pytest.fixture()
def inputs(tmp_path):
    m = Model.grid(14, 14, 5.0)
    m.layers.values = np.random.default_rng(3).uniform(1, 10, m.layers.values.shape)
    m.save(tmp_path / "m.npz")
    return tmp_path


def leftovers(mnt: Path) -> list[str]:
    return sorted(str(p.relative_to(mnt)) for p in mnt.rglob("*") if p.name != "filler")


COMMANDS = {
    "export-nir": lambda w, out: ["export-nir", "--model", w / "m.npz", "-o", out / "m.nir"],
    "train": lambda w, out: ["train", "--trials", "2", "--out", out / "run"],
}


@pytest.mark.parametrize("leave", [0, 2048, 16384])
@pytest.mark.parametrize("command", ["export-nir", "train", "import-legacy"])
def test_full_disk_is_one_line_exit_2_and_leaves_no_temp(tmpfs, inputs, leave, command):
    if command == "import-legacy":  # a 30 x 30 network written as a model file (~100 kB)
        argv = ["import-legacy", inputs / "net.pkl", "-o", tmpfs / "net.npz"]
        import pickle

        net = [[30, 30], 6, {}, []]
        for k in range(900):
            rc = (k // 30, k % 30)
            net[2][k], net[2][rc] = rc, k
            nbs = {j: [1.0 + (k % 9)] * 6 for j in (k - 1, k + 1) if 0 <= j < 900 and j // 30 == k // 30}
            net[3].append([k, (33.6 + 1e-5 * rc[0], -117.8 + 1e-5 * rc[1]), nbs, [], 0])
        (inputs / "net.pkl").write_bytes(pickle.dumps(net, protocol=4))
    else:
        argv = COMMANDS[command](inputs, tmpfs)
    fill(tmpfs, leave)
    r = spikenav(*argv, cwd=inputs)
    err = r.stderr.strip()
    assert r.returncode == 2, (r.returncode, err)  # never a crash (a segfault is -11)
    assert len(err.splitlines()) == 1 and "Traceback" not in err and "HDF5" not in err, err
    assert "space" in err or "full" in err, err
    left = leftovers(tmpfs)
    assert not [p for p in left if p.endswith(".tmp") or "-journal" in p], left  # no temporary file
    if command == "train":
        # A run refused before its configuration existed leaves nothing; after, it stays resumable.
        assert left == [] or "run/config.json" in left, left


def test_read_only_file_system(tmpfs, inputs):
    subprocess.run(["mount", "-o", "remount,ro", str(tmpfs)], check=True)
    for argv in (
        ["export-nir", "--model", inputs / "m.npz", "-o", tmpfs / "m.nir"],
        ["train", "--trials", "1", "--out", tmpfs / "run"],
    ):
        r = spikenav(*argv, cwd=inputs)
        err = r.stderr.strip()
        assert r.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert "read-only" in err.lower(), err
    assert leftovers(tmpfs) == []


def test_atomic_writer_full_disk_api(tmpfs):
    from spikenav._util.atomic import OutputWriteError, write_bytes_atomic

    (tmpfs / "keep.bin").write_bytes(b"old")
    with pytest.raises(OutputWriteError, match="No space left"):
        write_bytes_atomic(tmpfs / "keep.bin", os.urandom(200_000))
    assert (tmpfs / "keep.bin").read_bytes() == b"old"
    with pytest.raises(OutputWriteError):
        write_bytes_atomic(tmpfs / "new" / "dir" / "x.bin", os.urandom(200_000))
    assert leftovers(tmpfs) == ["keep.bin"]  # neither the temp file nor the folders made for it remain
