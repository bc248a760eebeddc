"""One output policy for every command: declared inputs and outputs, checked before any write.

Each command that writes registers a *declaration* with :func:`declare` (which also adds
``--force``): a function of the parsed arguments returning a :class:`Declaration`, every file
the command reads (:attr:`Declaration.inputs`: files named on the command line, files named
inside them such as a Nav2 YAML's image and masks, and input folders, whose files are all
inputs) and every file or folder it writes, side outputs included (:class:`Output`).

:func:`enforce` runs before the command does anything and refuses, with one line and exit 2,

* an output that resolves (symlinks, ``..``, hard links by ``st_dev``/``st_ino``) to an input,
  or to another output of the same call (a folder output's own files included);
* an output that exists as a FIFO, device, socket or directory (a folder output: a non-folder),
  or is a dangling symlink;
* an existing file the command would replace but did not create: a side output (a default
  name the user did not type, such as ``RUN/view.html`` or ``M2.legs.csv``), a file inside a
  folder output that is not the command's own (:attr:`Output.owned`), or a named output reached
  through a symlink. ``--force`` allows these (never the aliasing or kind refusals).

A file the user names with ``-o`` and that is a regular file is replaced, as ``cp`` would.

While the command runs, the atomic writers (:mod:`spikenav._util.atomic`) ask :func:`may_replace`
before every rename, so a file written that no declaration named cannot replace an existing
file either. When the command fails (:func:`rollback`), the files it created new and the
folders it made are removed again (only while they are still the ones it wrote), so the folder
is left as it was found; commands whose partial output is resumable (a training run) declare
``rollback=False`` and keep their own rules (:mod:`spikenav.runs.folder`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from spikenav._util.outpath import OutputPathError, check_kind, protect_inputs, resolve

#: Most files read from the input folders of one command (a run has ~350 checkpoints; a ROS 2
#: bag a handful): past this the folder is not walked further and the command is refused.
MAX_DECLARED_INPUT_FILES = 100_000


@dataclass(frozen=True)
class Output:
    """One path a command writes.

    path : the output; option : the option that names it, for messages (``"-o"``, ``"--table"``);
    kind : ``"file"`` or ``"dir"``; named : the user typed this path (False: a default or side
    output); files : for a folder, the names the command writes in it (checked like outputs);
    owned : ``owned(resolved_path)`` is true when what exists there is this command's own
    earlier output (a run folder with its ``config.json``, a page spikenav wrote), which may be
    replaced without ``--force``.
    """

    path: str | os.PathLike
    option: str
    kind: str = "file"
    named: bool = True
    files: tuple[str, ...] = ()
    owned: Callable[[Path], bool] | None = None


@dataclass
class Declaration:
    """Everything one command reads (``inputs``: files or folders) and writes (``outputs``)."""

    inputs: list = field(default_factory=list)
    outputs: list[Output] = field(default_factory=list)
    rollback: bool = True


@dataclass
class _State:
    active: bool = False
    force: bool = False
    rollback: bool = True
    files: set = field(default_factory=set)  # declared file outputs that may be replaced
    dirs: list = field(default_factory=list)  # (folder, may replace what is in it)
    written: set = field(default_factory=set)  # identities of files this command wrote
    new_files: list = field(default_factory=list)  # (path, identity) created by this command
    made_dirs: list = field(default_factory=list)


_STATE = _State()


def declare(parser, declaration: Callable) -> None:
    """Give a sub-command's parser ``--force`` and its declaration (``declaration(args)``)."""
    parser.add_argument(
        "--force", action="store_true", help="replace existing files this command did not create (never an input)"
    )
    parser.set_defaults(declare=declaration)


def identity(path) -> tuple[int, int] | None:
    """``(st_dev, st_ino)`` of ``path`` followed through symlinks, or None when it is missing."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


def _input_files(inputs: Iterable) -> list[Path]:
    """Every input file: the files themselves, and every file under an input folder (bounded)."""
    found: list[Path] = []
    for raw in inputs:
        if raw is None:
            continue
        p = resolve(raw)
        if not os.path.isdir(p):
            found.append(p)
            continue
        for root, dirs, names in os.walk(p):
            dirs.sort()
            for n in names:
                found.append(Path(root) / n)
                if len(found) > MAX_DECLARED_INPUT_FILES:
                    raise OutputPathError(f"input folder {raw} holds over {MAX_DECLARED_INPUT_FILES} files")
    return found


def _is_ours(out: Output, path: Path) -> bool:
    try:
        return bool(out.owned is not None and out.owned(path))
    except (OSError, ValueError):
        return False


class _Seen:
    """Paths and identities already claimed by an input or an output of this call."""

    def __init__(self):
        self.paths: dict[Path, str] = {}
        self.ids: dict[tuple[int, int], str] = {}

    def add_input(self, path: Path) -> None:
        """Inputs may alias each other (the same file read twice is harmless)."""
        self.paths.setdefault(path, f"an input ({path})")
        ident = identity(path)
        if ident is not None:
            self.ids.setdefault(ident, f"an input ({path})")

    def claim(self, path: Path, what: str, option: str, shown) -> None:
        ident = identity(path)
        other = self.paths.get(path) or (self.ids.get(ident) if ident is not None else None)
        if other is not None:
            raise OutputPathError(f"{option} {shown} is also {other} of this command; choose another output")
        self.paths[path] = what
        if ident is not None:
            self.ids[ident] = what


def _refuse_existing(option: str, shown, why: str) -> None:
    raise OutputPathError(f"{option} {shown} exists and {why}; pass --force to replace it, or choose another output")


def enforce(decl: Declaration, force: bool = False) -> dict[str, Path]:
    """Check a command's declaration before it writes anything (see module notes).

    Returns
    -------
    dict
        The resolved path of every output, by option.

    Raises
    ------
    OutputPathError
        An output aliases an input or another output, is the wrong kind of file, or would
        replace a file the command did not create (without ``force``).
    """
    reset()
    ours = {resolve(o.path) for o in decl.outputs if o.kind == "file" and _is_ours(o, resolve(o.path))}
    seen = _Seen()
    inputs = [p for p in _input_files(decl.inputs) if p not in ours]
    for p in inputs:
        seen.add_input(p)
    resolved: dict[str, Path] = {}
    for o in decl.outputs:
        path = resolve(o.path)
        check_kind(path, o.kind, o.option, o.path)
        seen.claim(path, f"the output {o.option} ({o.path})", o.option, o.path)
        resolved.setdefault(o.option, path)
        replace_ok = force or _is_ours(o, path)
        if o.kind == "dir":
            for name in o.files:
                inner = path / name
                check_kind(inner, "file", o.option, inner)
                seen.claim(inner, f"the output {o.option} ({inner})", o.option, inner)
                if os.path.exists(inner) and not replace_ok:
                    _refuse_existing(o.option, inner, f"is not this command's own (no earlier output in {o.path})")
            _STATE.dirs.append((path, replace_ok))
            continue
        if os.path.exists(path) and not replace_ok:
            if not o.named:
                _refuse_existing(o.option, o.path, "was not written by this command (a default output name)")
            if os.path.islink(o.path):
                _refuse_existing(o.option, o.path, f"is a symlink to {path}")
        _STATE.files.add(path)
    protect_inputs(inputs)
    _STATE.active, _STATE.force, _STATE.rollback = True, force, decl.rollback
    return resolved


def may_replace(path: Path) -> None:
    """Refuse an atomic rename over an existing file the running command did not create."""
    if not _STATE.active or _STATE.force or not os.path.exists(path):
        return
    if identity(path) in _STATE.written or path in _STATE.files:
        return
    for folder, replace_ok in _STATE.dirs:
        if replace_ok and (path == folder or folder in path.parents):
            return
    raise OutputPathError(f"{path} exists and this command did not create it; pass --force to replace it")


def note_written(path: Path, was_new: bool) -> None:
    """Record a file the running command wrote (``was_new``: nothing was at ``path`` before)."""
    ident = identity(path)
    if ident is None:
        return
    _STATE.written.add(ident)
    if was_new and _STATE.active:
        _STATE.new_files.append((path, ident))


def note_made_dirs(dirs: Iterable[Path]) -> None:
    """Record folders made for the running command's outputs (removed again on failure)."""
    if _STATE.active:
        _STATE.made_dirs.extend(dirs)


def rollback() -> None:
    """After a failure: remove the files the command created and the folders it made (if empty)."""
    if not (_STATE.active and _STATE.rollback):
        return
    for path, ident in reversed(_STATE.new_files):
        if identity(path) == ident and not os.path.islink(path):
            try:
                os.unlink(path)
            except OSError:
                pass
    for d in reversed(_STATE.made_dirs):
        try:
            os.rmdir(d)
        except OSError:
            pass


def reset() -> None:
    """Forget the running command's declaration (the CLI calls this when a command ends)."""
    global _STATE
    _STATE = _State()


def has_marker(marker: bytes, head_bytes: int = 4096) -> Callable[[Path], bool]:
    """An :attr:`Output.owned` test: the file's first ``head_bytes`` hold ``marker``."""

    def test(path: Path) -> bool:
        if not os.path.isfile(path):
            return False
        with open(path, "rb") as fh:
            return marker in fh.read(head_bytes)

    return test


def new_or_marked(*markers: str) -> Callable[[Path], bool]:
    """An :attr:`Output.owned` test for a folder: missing, empty, or holding one of ``markers``."""

    def test(path: Path) -> bool:
        if not os.path.exists(path):
            return True
        return not any(os.scandir(path)) or any(os.path.exists(Path(path) / m) for m in markers)

    return test
