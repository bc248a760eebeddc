"""Training-run folders: creating, locking, cleaning up, and validating what a run reads back.

Layout (see :mod:`spikenav.learning.agent`)::

    RUN/config.json   RUN/truth.npz   RUN/checkpoints/trial_NNNN.npz
    RUN/model.npz     RUN/trials.sqlite   RUN/.lock

Never destroy what the command did not create. :func:`open_run_folder` resolves ``RUN``
(:func:`spikenav._util.outpath.resolve`: ``v/ghost/..`` is ``v``), records the exact folders and
files it makes, and on refusal or interruption before ``config.json`` exists removes those and
only those (``rmdir`` for folders, so a folder holding anything else stays). Stale temporary
files of a killed writer are removed only for the names a run writes, so a user's own
``.*.tmp`` files are never touched. A ``.lock`` the call created is removed with the rest.

Everything read back (``config.json``, ``truth.npz``, checkpoints) is checked against its
schema; a file that fails becomes a :class:`RunError` (one line, exit 2).
"""

from __future__ import annotations

import json
import os
import signal
import stat
import threading
import zipfile
from contextlib import contextmanager
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from spikenav._util.atomic import atomic_write, remove_stale_temps, write_text_atomic
from spikenav._util.jsonio import loads_bounded
from spikenav._util.numbers import is_finite_number
from spikenav._util.outpath import check_output, make_dirs, remove_created
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_JSON_BYTES, MAX_MODEL_EDGES, MAX_NPZ_MEMBERS
from spikenav.formats.npzread import read_npy_members

#: Files a run writes (glob patterns), per folder: the only temporary files cleaned up.
RUN_FILES = ("config.json", "truth.npz", "model.npz")
CHECKPOINT_FILES = ("trial_*.npz",)


class RunError(SpikenavError):
    """A run directory cannot be created or resumed as asked."""


def checkpoint_path(run: Path, trial: int) -> Path:
    """``RUN/checkpoints/trial_NNNN.npz``."""
    return Path(run) / "checkpoints" / f"trial_{trial:04d}.npz"


def checkpoints(run: Path) -> list[tuple[int, Path]]:
    """Every ``(trial, path)`` checkpoint of a run, by trial."""
    found = []
    for p in (Path(run) / "checkpoints").glob("trial_*.npz"):
        try:
            found.append((int(p.stem.split("_")[1]), p))
        except (IndexError, ValueError):
            continue
    return sorted(found)


def latest_checkpoint(run: Path, at_most: int | None = None) -> tuple[int, Path] | None:
    """The newest checkpoint of a run, optionally no later than trial ``at_most``.

    Parameters
    ----------
    run : Path
        Run directory.
    at_most : int, optional
        Ignore checkpoints after this trial.

    Returns
    -------
    (int, Path) or None
        Trial number and file, or None when there is none.
    """
    found = [c for c in checkpoints(run) if at_most is None or c[0] <= at_most]
    return found[-1] if found else None


@contextmanager
def _interrupts_held():
    """Hold SIGINT and SIGTERM until the block is done (main thread; elsewhere a no-op).

    Making a folder or the lock and recording that we made it must happen together: an
    interrupt between the two would leave a file the cleanup does not know it may remove.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def run_lock(run: Path, created: list[Path] | None = None):
    """Hold ``RUN/.lock`` (an exclusive ``flock``) for the duration; the kernel drops it if the
    process dies, so a killed run never leaves a stale lock.

    Parameters
    ----------
    run : Path
    created : list, optional
        The lock file's path is appended when this call created it.

    Raises
    ------
    RunError
        Another process is training in ``run``.
    """
    try:
        import fcntl
    except ImportError:  # no flock on this platform: run unlocked
        yield
        return
    lock = Path(run) / ".lock"
    try:
        with _interrupts_held():
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
            if created is not None:
                created.append(lock)
    except FileExistsError:
        try:  # O_NONBLOCK: a FIFO planted as .lock must not hang the open
            fd = os.open(lock, os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError as exc:
            raise RunError(f"cannot open the run lock {lock}: {exc.strerror or exc}") from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise RunError(f"the run lock {lock} is not a regular file") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunError(f"another process is training in {run}") from None
        yield
    finally:
        os.close(fd)


@contextmanager
def open_run_folder(out: str | Path, established=lambda run: (run / "config.json").exists()):
    """Create (if needed), lock and yield the resolved run folder; undo only what this call made.

    Parameters
    ----------
    out : str or Path
        The ``--out`` folder.
    established : callable
        ``established(run)`` is true once the folder holds a run worth keeping (default: its
        ``config.json`` exists). Until then a refusal or interruption removes what this call
        created, and nothing else.

    Yields
    ------
    (Path, list of Path)
        The resolved folder, and the list of files the caller creates in it (append to it).

    Raises
    ------
    RunError, OutputPathError
        The folder cannot be made or is locked by another process.
    """
    run = check_output(out, kind="dir", option="--out")
    files: list[Path] = []
    dirs: list[Path] = []
    try:
        with _interrupts_held():  # the folders made and their list, together
            dirs = make_dirs(run)
        with run_lock(run, files):
            if established(run) or dirs:
                # A writer killed mid-write left its temporary file; nobody else writes here (we hold the lock).
                remove_stale_temps(run, names=RUN_FILES)
                remove_stale_temps(run / "checkpoints", names=CHECKPOINT_FILES)
            yield run, files
    finally:  # refused, interrupted or done without a run worth keeping: undo what this call made
        if not established(run):
            for f in reversed(files):
                try:
                    os.unlink(f)
                except OSError:
                    pass
            remove_created(dirs)


# ---------------------------------------------------------------------- validated reading
def read_run_config(run: Path, config_cls, calibration_cls) -> tuple[dict, object, dict]:
    """Read and check ``RUN/config.json``.

    Parameters
    ----------
    run : Path
    config_cls : the run settings' dataclass (``TrainConfig``).
    calibration_cls : the calibration dataclass (``Calibration``).

    Returns
    -------
    (dict, config, dict)
        The raw JSON, the settings, and the calibrations by layer.

    Raises
    ------
    RunError
        Unreadable, not JSON, of another format, or fields of the wrong type.
    """
    path = Path(run) / "config.json"
    try:
        if not path.is_file():
            raise ValueError("not a regular file")
        if path.stat().st_size > MAX_JSON_BYTES:
            raise ValueError(f"over {MAX_JSON_BYTES} bytes")
        saved = loads_bounded(path.read_bytes())
        if (
            not isinstance(saved, dict)
            or not isinstance(saved.get("config"), dict)
            or not isinstance(saved.get("calibration"), dict)
        ):
            raise ValueError("expected an object with 'config' and 'calibration' objects")
        known = {f.name: f for f in fields(config_cls)}
        cfg = saved["config"]
        unknown = [k for k in cfg if k not in known]
        if unknown:
            raise ValueError(f"unknown setting {unknown[0]!r}")
        defaults = config_cls()
        for k, v in cfg.items():
            _check_type(k, v, getattr(defaults, k))
        config = config_cls(**cfg)
        calibration = {}
        cal_fields = {f.name for f in fields(calibration_cls)}
        for name, c in saved["calibration"].items():
            if not isinstance(c, dict) or set(c) - cal_fields:
                raise ValueError(f"calibration {name!r} is not an object of {sorted(cal_fields)}")
            for k, v in c.items():
                if not is_finite_number(v):
                    raise ValueError(f"calibration {name}.{k} is not a finite number ({v!r})")
            calibration[name] = calibration_cls(**c)
    except (ValueError, KeyError, TypeError, OSError, RecursionError) as exc:
        raise RunError(f"{path} is not a readable run configuration ({exc})") from None
    return saved, config, calibration


def write_run_config(run: Path, config: Any, calibration: dict[str, Any], **extra: Any) -> None:
    """Write ``run/config.json`` (atomically): the run's settings, its calibration and ``extra`` sections.

    Written last when a run folder is made: until it exists the folder holds no run, and a
    relaunch starts afresh (:func:`open_run_folder`). :func:`read_run_config` reads it back.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from dataclasses import dataclass
    >>> from spikenav.runs.folder import write_run_config
    >>> @dataclass
    ... class Settings:
    ...     seed: int = 3
    >>> run = pathlib.Path(tempfile.mkdtemp())
    >>> write_run_config(run, Settings(), {}, ros={"drive": "sim"})
    >>> json.loads((run / "config.json").read_text())["config"], json.loads((run / "config.json").read_text())["ros"]
    ({'seed': 3}, {'drive': 'sim'})
    """
    doc = {
        "format": "spikenav-run",
        "version": 1,
        "config": asdict(config),
        "calibration": {k: v.to_dict() for k, v in calibration.items()},
        **extra,
    }
    write_text_atomic(run / "config.json", json.dumps(doc, indent=1, sort_keys=True))


def _check_type(key: str, value, default) -> None:
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float):
        ok = is_finite_number(value)
    elif isinstance(default, str):
        ok = isinstance(value, str)
    elif isinstance(default, dict):
        ok = isinstance(value, dict)
    else:
        ok = True
    if not ok:
        raise ValueError(f"setting {key!r} is {value!r}, expected a {type(default).__name__}")


def save_truth(path: Path, truth: dict[str, np.ndarray]) -> None:
    """Write ``RUN/truth.npz`` atomically (one float64 array per layer)."""
    # Any: numpy's stub types **kwds beside savez's own keyword allow_pickle (a layer is never so named)
    arrays: dict[str, Any] = {k: np.asarray(v, float) for k, v in truth.items()}
    with atomic_write(path) as fh:
        np.savez(fh, **arrays)


def load_truth(run: Path, n_edges: int | None = None) -> dict[str, np.ndarray]:
    """Read ``RUN/truth.npz``: the world's expected cost per edge and layer.

    Parameters
    ----------
    run : Path
    n_edges : int, optional
        When given, every array must have this length.

    Raises
    ------
    RunError
        Missing, not an NPZ of 1-D float arrays, too large, or of the wrong length.
    """
    path = Path(run) / "truth.npz"
    try:
        members = read_npy_members(path, allowed=None, max_members=MAX_NPZ_MEMBERS, max_elements=MAX_MODEL_EDGES)
    except SpikenavError as exc:
        raise RunError(f"{path} is not a readable truth file ({exc})") from None
    out = {}
    for k, a in members.items():
        if a.ndim != 1 or a.dtype.kind not in "fi" or (n_edges is not None and len(a) != n_edges):
            raise RunError(f"{path}: {k} is not a per-edge cost array (shape {a.shape}, dtype {a.dtype})")
        out[k] = a.astype(float)
    return out


def restore_checkpoint(path: Path, agent_rng: np.random.Generator, world):
    """Load a checkpoint model and put the agent's RNG and the world back in its state.

    Returns
    -------
    Model
        The model, with ``meta["checkpoint"]`` removed.

    Raises
    ------
    RunError
        Not a model file, no ``checkpoint`` metadata, or a state the RNG or world refuses.
    """
    from spikenav.model import load

    try:
        model = load(path)
        state = model.meta.pop("checkpoint", None)
        if not isinstance(state, dict) or not {"agent_rng", "world"} <= set(state):
            raise ValueError("no checkpoint state (agent_rng, world) in its metadata")
        rng_state = state["agent_rng"]
        if (
            not isinstance(rng_state, dict)
            or rng_state.get("bit_generator") != agent_rng.bit_generator.state["bit_generator"]
        ):
            raise ValueError("the agent RNG state is not of this run's generator")
        agent_rng.bit_generator.state = rng_state
        world.load_state_dict(state["world"])
    except SpikenavError as exc:
        raise RunError(f"checkpoint {path}: {exc}") from None
    except (ValueError, KeyError, TypeError, IndexError, AttributeError, OverflowError) as exc:
        raise RunError(f"checkpoint {path} cannot be resumed ({type(exc).__name__}: {exc})") from None
    return model


def is_zip(path: Path) -> bool:
    """Whether ``path`` is a regular file holding a zip archive."""
    return Path(path).is_file() and zipfile.is_zipfile(path)


def dumps_config(config: dict) -> str:
    """The ``config.json`` text."""
    return json.dumps(config, indent=1, sort_keys=True)
