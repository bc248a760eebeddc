"""Output-path guard: never destroy what a command did not create.

Every command that writes (``-o``/``--out``/``--figures``/...) calls :func:`check_output` on
each output path **before any work starts**, passing the paths the same command reads::

    from spikenav._util.outpath import check_output

    out = check_output(args.out, inputs=[args.model], kind="file", option="-o")

It returns the output's resolved path (use it from then on) and raises
:class:`OutputPathError` (a :class:`~spikenav.core.errors.SpikenavError`: one line, exit 2) when
the output

* is one of the inputs: same resolved path, or same file (``os.stat`` device and inode, so a
  hard link or a symlink to an input is caught too);
* exists but is not of the expected kind: a device, FIFO, socket or directory where a file is
  expected (``kind="file"``), or a non-directory where a directory is expected
  (``kind="dir"``); or a dangling symlink.

Inputs passed to :func:`check_output` are also *protected* for the rest of the command: the
atomic writers (:mod:`spikenav._util.atomic`) refuse to replace a protected file, so a file
written beside the named output (``FILE.html``, a figure in ``--figures DIR``) cannot replace
an input either. The CLI clears the protection when a command ends (:func:`clear_protected`).

Paths are resolved by :func:`resolve`: symlinks and ``..`` of the deepest *existing* ancestor
are resolved by the OS (``Path.resolve``), the missing rest is normalised lexically. So
``victim/ghost/..`` is ``victim`` (not a new folder ``ghost`` whose parent is then believed
new), and ``link/..`` is the parent of the link's target, as the kernel sees it.

Folders a command creates are created by :func:`make_dirs`, which returns exactly the
directories it made, in order; on refusal or interruption :func:`remove_created` removes
those and only those (``rmdir``: never a folder that holds anything else).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterable
from pathlib import Path

from spikenav.core.errors import SpikenavError


class OutputPathError(SpikenavError, ValueError):
    """An output path that would replace an input, a device, a FIFO or a folder."""


_PROTECTED: set[tuple[int, int]] = set()


def resolve(path: str | os.PathLike) -> Path:
    """Absolute path as the kernel would reach it, even if its tail does not exist yet.

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    Path
        The deepest existing ancestor resolved (symlinks, ``..``), the rest normalised
        lexically (no symlink can hide in components that do not exist).
    """
    p = Path(os.fspath(path)).expanduser()
    if not p.is_absolute():
        p = Path(os.getcwd()) / p
    parts = p.parts
    for k in range(len(parts), 0, -1):
        head = Path(*parts[:k])
        if os.path.exists(head):
            try:
                base = head.resolve(strict=True)
            except (OSError, RuntimeError):  # a symlink loop or an unreadable component
                base = Path(os.path.realpath(head))
            rest = parts[k:]
            return Path(os.path.normpath(os.path.join(base, *rest))) if rest else base
    return Path(os.path.normpath(p))


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


def check_output(
    path: str | os.PathLike,
    inputs: Iterable[str | os.PathLike | None] = (),
    *,
    kind: str = "file",
    option: str = "--out",
) -> Path:
    """Refuse an output path that would destroy an input or something not a plain file/folder.

    Parameters
    ----------
    path : str or PathLike
        The output the command will write.
    inputs : iterable of paths (None entries are skipped)
        Every file or folder the same command reads. They become protected (see module notes).
    kind : {"file", "dir"}
        What the output is: a file replaced atomically, or a folder written into.
    option : str
        The option's name, for the message (``"-o"``, ``"--out"``, ``"--figures"``).

    Returns
    -------
    Path
        The resolved output path.

    Raises
    ------
    OutputPathError
        The output is an input, or exists as the wrong kind of file (see module notes).
    """
    if kind not in ("file", "dir"):
        raise ValueError(f"kind must be 'file' or 'dir', got {kind!r}")
    out = resolve(path)
    ins = [Path(os.fspath(i)) for i in inputs if i is not None]
    protect_inputs(ins)
    out_id = _identity(out)
    for i in ins:
        if resolve(i) == out or (out_id is not None and _identity(i) == out_id):
            raise OutputPathError(f"{option} {path} is also an input of this command ({i}); choose another output")
    check_kind(out, kind, option, path)
    return out


def check_kind(path: Path, kind: str, option: str, shown) -> os.stat_result | None:
    """The ``stat`` of an output at resolved ``path`` (None when it does not exist yet); refuses a
    dangling symlink, an unreadable entry, and one that is not a regular file (``kind="file"``)
    or not a directory (``kind="dir"``). ``shown`` is the path as the user gave it.
    """
    if os.path.islink(path) and not os.path.exists(path):
        raise OutputPathError(f"{option} {shown} is a dangling symlink")
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise OutputPathError(f"{option} {shown}: {exc.strerror or exc}") from None
    if kind == "file" and not stat.S_ISREG(st.st_mode):
        raise OutputPathError(
            f"{option} {shown} exists and is {describe_mode(st.st_mode)}, not a regular file; refusing to replace it"
        )
    if kind == "dir" and not stat.S_ISDIR(st.st_mode):
        raise OutputPathError(f"{option} {shown} exists and is {describe_mode(st.st_mode)}, not a directory")
    return st


def describe_mode(mode: int) -> str:
    """``"a directory"``, ``"a FIFO"``, ... for an ``st_mode``."""
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISREG, "a regular file"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def regular_input(path, what: str, max_bytes: int | None = None, error=OutputPathError) -> os.stat_result:
    """``stat`` an input (never opened): a regular file of at most ``max_bytes``, else ``error``.

    A FIFO given as an input would block the ``open`` until a writer comes; a device could be
    read without end. Both are refused by their ``st_mode`` alone.
    """
    try:
        st = os.stat(path)
    except OSError as exc:
        raise error(f"{what} {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {path} is {describe_mode(st.st_mode)}, not a regular file")
    if max_bytes is not None and st.st_size > max_bytes:
        raise error(f"{what} {path} is {st.st_size} bytes, over the {max_bytes} a {what} may have")
    return st


def sized_regular_file(path: Path, limit: int, error: type[Exception], missing: str, label: str = "") -> int:
    """The size of ``path`` (never opened): a regular file of at most ``limit`` bytes, else ``error``.

    The messages read ``{missing} {path}`` (no such file), ``cannot read {label}{path}: why``,
    ``{label}{path} is not a regular file`` and ``{label}{path} is N bytes, over the limit of
    {limit}``: the model file's reader and the sweep's SPEC reader share them.
    """
    try:
        st = path.stat()
    except FileNotFoundError:
        raise error(f"{missing} {path}") from None
    except OSError as exc:
        raise error(f"cannot read {label}{path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{label}{path} is not a regular file")
    if st.st_size > limit:
        raise error(f"{label}{path} is {st.st_size} bytes, over the limit of {limit}")
    return st.st_size


def protect_inputs(paths: Iterable[str | os.PathLike]) -> None:
    """Mark files as inputs of the running command: atomic writers will not replace them."""
    for p in paths:
        ident = _identity(Path(os.fspath(p)))
        if ident is not None:
            _PROTECTED.add(ident)


def is_protected(path: str | os.PathLike) -> bool:
    """Whether ``path`` (followed through symlinks) is a protected input."""
    ident = _identity(Path(os.fspath(path)))
    return ident is not None and ident in _PROTECTED


def clear_protected() -> None:
    """Forget every protected input (the CLI calls this when a command ends)."""
    _PROTECTED.clear()


def make_dirs(path: str | os.PathLike) -> list[Path]:
    """Create ``path`` and its missing parents; return exactly the directories made, in order.

    Parameters
    ----------
    path : str or PathLike
        Resolved first (:func:`resolve`).

    Returns
    -------
    list of Path
        Directories this call created, outermost first (empty when ``path`` existed).

    Raises
    ------
    OutputPathError
        A component exists and is not a directory.
    """
    target = resolve(path)
    missing = []
    p = target
    while not os.path.lexists(p):
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    if os.path.lexists(p) and not os.path.isdir(p):
        raise OutputPathError(f"{p} exists and is not a directory")
    created: list[Path] = []
    try:
        for d in reversed(missing):
            try:
                os.mkdir(d)
            except FileExistsError:  # made by someone else meanwhile: not ours to remove
                if not os.path.isdir(d):
                    raise OutputPathError(f"{d} exists and is not a directory") from None
                continue
            created.append(d)
    except BaseException:
        remove_created(created)
        raise
    return created


def remove_created(created: Iterable[Path]) -> None:
    """Remove directories :func:`make_dirs` made, innermost first, only while they are empty."""
    for d in reversed(list(created)):
        try:
            os.rmdir(d)
        except OSError:  # not empty (someone put something there) or gone: leave it
            pass


def discard_partial(tmp: str | os.PathLike | None, created: Iterable[Path]) -> None:
    """Undo a write that did not finish: remove its temporary file (None: none left) and the
    folders :func:`make_dirs` made for it (the atomic writers and the download share this).
    """
    if tmp is not None:
        try:
            os.unlink(tmp)
        except OSError:  # already gone
            pass
    remove_created(created)
