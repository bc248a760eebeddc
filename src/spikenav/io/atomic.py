"""Atomic file writes: write a temporary file beside the target, fsync, then rename over it.

A reader never sees a half-written file, and a crash leaves the previous version intact. The
directory is fsynced after the rename so the new name survives a power cut too. A process
killed mid-write leaves its temporary file (``.NAME.XXXXXXXX.tmp``) behind; writers that own a
directory remove those with :func:`remove_stale_temps` when they start.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp"):
    """Context manager yielding a temporary path beside ``path`` for a writer that wants a file
    name (matplotlib, h5py, ...); on success the file is fsynced and renamed over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


@contextmanager
def atomic_write(path: str | Path, mode: str = "wb"):
    """Context manager yielding a file object; on success it replaces ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, mode) as fh:
        yield fh


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # some platforms cannot open a directory; the rename is still atomic
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def remove_stale_temps(directory: str | Path, suffix: str = ".tmp") -> list[Path]:
    """Delete temporary files a killed :func:`atomic_path` writer left in ``directory``.

    Only call this for a directory no other process is writing into (e.g. a run directory
    held under its lock).

    Parameters
    ----------
    directory : str or Path
    suffix : str
        The ``suffix`` the writers used.

    Returns
    -------
    list of Path
        The files removed.
    """
    removed = []
    d = Path(directory)
    if not d.is_dir():
        return removed
    for p in d.glob(f".*{suffix}"):
        if p.is_file():
            p.unlink(missing_ok=True)
            removed.append(p)
    return removed


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))
