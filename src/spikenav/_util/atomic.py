"""Atomic file writes: write a temporary file beside the target, fsync, then rename over it.

A reader never sees a half-written file, and a crash leaves the previous version intact. The
directory is fsynced after the rename so the new name survives a power cut too. A process
killed mid-write leaves its temporary file (``.NAME.XXXXXXXX.tmp``) behind; writers that own a
directory remove those with :func:`remove_stale_temps` when they start.
"""

from __future__ import annotations

import errno
import os
import re
import stat
import tempfile
from contextlib import contextmanager
from fnmatch import fnmatch
from pathlib import Path

from spikenav._util import outpolicy
from spikenav._util.outpath import OutputPathError, describe_mode, discard_partial, is_protected, make_dirs, resolve
from spikenav.core.errors import SpikenavError

#: errno values that mean "this output cannot be written here" (full disk, quota, read-only).
_NO_ROOM = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG}


class OutputWriteError(SpikenavError, OSError):
    """An output could not be written (full disk, quota, read-only file system); nothing was left behind."""

    def __str__(self) -> str:
        return str(self.strerror)


def _refuse_target(path: Path) -> None:
    """Refuse to replace anything but a regular file, or a file the running command reads."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise OutputPathError(f"{path} is a dangling symlink; refusing to write through it") from None
        return
    except OSError:
        return  # the write itself will report it
    if not stat.S_ISREG(st.st_mode):
        raise OutputPathError(f"{path} is {describe_mode(st.st_mode)}, not a regular file; refusing to replace it")
    if is_protected(path):
        raise OutputPathError(f"{path} is an input of this command; refusing to overwrite it")
    outpolicy.may_replace(path)


#: Longest target name whose temporary file keeps the whole name (``.NAME.XXXXXXXX.tmp``): a
#: file system allows 255 bytes per name, so a longer target's temp file gets a shortened prefix.
_FULL_TEMP_NAME = 200


def temp_prefix(path: Path) -> str:
    """Prefix of the temporary file beside ``path``: ``.NAME.`` or, for a long name, ``.NAME[:32]~.``."""
    name = path.name
    if len(os.fsencode(name)) <= _FULL_TEMP_NAME:
        return f".{name}."
    return f".{name[:32]}~."


@contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp"):
    """Context manager yielding a temporary path beside ``path`` for a writer that wants a file
    name (matplotlib, h5py, ...); on success the file is fsynced and renamed over ``path``.

    ``path`` is resolved first (symlinks, ``..``; :func:`spikenav._util.outpath.resolve`). An
    existing ``path`` that is not a regular file (device, FIFO, directory, ...) or is an input
    of the running command is refused with :class:`~spikenav._util.outpath.OutputPathError`
    before anything is written. Folders made for ``path`` are removed again if the write fails.
    A full disk, an exceeded quota or a read-only file system raise :class:`OutputWriteError`
    (one line) with the temporary file removed.
    """
    path = resolve(path)
    _refuse_target(path)
    created = make_dirs(path.parent)
    outpolicy.note_made_dirs(created)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix=suffix, dir=path.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        _refuse_target(path)  # it may have changed while we wrote
        was_new = not os.path.lexists(path)
        os.replace(tmp, path)
        tmp = None
        outpolicy.note_written(path, was_new)
        _fsync_dir(path.parent)
    except BaseException as exc:
        discard_partial(tmp, created)
        if isinstance(exc, OSError) and not isinstance(exc, SpikenavError) and exc.errno in _NO_ROOM:
            raise OutputWriteError(exc.errno, f"cannot write {path}: {os.strerror(exc.errno)}") from None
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


#: Name of a temporary file :func:`atomic_path` makes: ``.NAME.XXXXXXXX.tmp`` (mkstemp's 8 characters).
_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.[A-Za-z0-9_]{8}(?P<suffix>\.[^.]+)$")


def remove_stale_temps(directory: str | Path, suffix: str = ".tmp", names: tuple[str, ...] | None = None) -> list[Path]:
    """Delete temporary files a killed :func:`atomic_path` writer left in ``directory``.

    Only call this for a directory no other process is writing into (e.g. a run directory
    held under its lock). Only names of the form ``.NAME.XXXXXXXX.tmp`` are touched, and with
    ``names`` only those whose ``NAME`` matches one of the glob patterns (the files the caller
    writes), so a user's own ``.notes.tmp`` is never removed.

    Parameters
    ----------
    directory : str or Path
    suffix : str
        The ``suffix`` the writers used.
    names : tuple of str, optional
        Glob patterns of the target names the caller writes (e.g. ``("config.json", "trial_*.npz")``).

    Returns
    -------
    list of Path
        The files removed.
    """
    removed: list[Path] = []
    d = Path(directory)
    if not d.is_dir():
        return removed
    for p in d.glob(f".*{suffix}"):
        m = _TEMP_RE.match(p.name)
        if not m or m.group("suffix") != suffix:
            continue
        if names is not None and not any(fnmatch(m.group("name"), pat) for pat in names):
            continue
        if p.is_file() and not p.is_symlink():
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
