"""The authors' released data: where it is, and fetching it (``spikenav data fetch``).

Two places hold it, looked at in this order by every command that reads the authors' data:

1. **fetched**: the files ``spikenav data fetch`` downloaded from the public repository
   ``bainro/jackal_melodic`` at the pinned commit, checked against the sha256 of
   :data:`REGISTRY` and stored under :func:`data_home` (pooch's OS cache,
   ``~/.cache/spikenav/aldrich`` on Linux; override with ``SPIKENAV_DATA``), in the
   repository's own layout (``fixed_wgts.pkl``, ``adaptive/``, ``pathanalysis/paths/``,
   ``wps/``, ``pathanalysis/*_pths.pkl``);
2. **shared**: the part of the release in ``<checkout>/../shared/data/aldrich`` (override the
   folder with ``SPIKENAV_SHARED``), which is only on the project's own machines.

The data is never copied into the project. :func:`locate` returns an item's path and which of
the two it came from; code that uses the data goes on without it when it is absent.

The registry (``data_registry.tsv`` beside this module) lists, per file, its group, its path in
the repository, its size and its sha256. It was generated once from the release's
``MANIFEST.tsv`` with :func:`registry_from_manifest`: metadata about public files, not the data.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from spikenav.core.errors import SpikenavError

#: The groups of ``spikenav data fetch --only`` (all are fetched by default).
GROUPS = ("network", "adaptive", "routes", "checkpoints", "paths")
DEFAULT_BASE_URL = "https://raw.githubusercontent.com/bainro/jackal_melodic/{commit}"
_REGISTRY_FILE = Path(__file__).with_name("data_registry.tsv")

#: Items the commands read: name -> (path in a fetched tree, path in ../shared/data/aldrich).
ITEMS = {
    "network": ("fixed_wgts.pkl", "fixed_wgts.pkl"),
    "chkpt": ("chkpt.pkl", "chkpt.pkl"),
    "adaptive": ("adaptive", "adaptive"),
    "routes": ("pathanalysis/paths", "routes"),
    "checkpoints": ("wps", "wps"),
    "paths": ("pathanalysis", "pathanalysis"),
}


class DataError(SpikenavError):
    """The authors' data could not be fetched or found (the message says which file and why)."""


class DataUnreachableError(DataError):
    """No connection to the data server (no network, DNS failure, refused, timed out)."""


class DataHashError(DataError):
    """A downloaded file did not match its sha256; it was not kept."""


@dataclass(frozen=True)
class Entry:
    """One file of the authors' data in the registry: its group, path under the data root, size in bytes and sha256."""

    group: str
    path: str
    size: int
    sha256: str


@dataclass(frozen=True)
class Registry:
    """The registry of the authors' data files at one upstream commit."""

    commit: str
    entries: tuple[Entry, ...]

    def select(self, groups: Iterable[str] | None = None) -> list[Entry]:
        """Entries of the given groups (all by default), in registry order."""
        wanted = set(GROUPS if groups is None else groups)
        unknown = wanted - set(GROUPS)
        if unknown:
            raise DataError(f"unknown data group(s) {', '.join(sorted(unknown))}; choose from {', '.join(GROUPS)}")
        return [e for e in self.entries if e.group in wanted]


def group_of(path: str) -> str | None:
    """The fetch group of a release path, or None if the project does not use that file."""
    parts = path.split("/")
    if path in ("fixed_wgts.pkl", "chkpt.pkl"):
        return "network"
    if parts[0] == "adaptive" and len(parts) == 2:
        return "adaptive"
    if parts[0] == "wps" and len(parts) == 2:
        return "checkpoints"
    if parts[:2] == ["pathanalysis", "paths"] and len(parts) == 3:
        return "routes"  # the logs at the top of pathanalysis/paths/ (its subfolders are not routes)
    if parts[0] == "pathanalysis" and len(parts) == 2 and path.endswith("_pths.pkl"):
        return "paths"
    return None


def registry_from_manifest(manifest: str | Path) -> Registry:
    """The registry of the files the project uses, from a release ``MANIFEST.tsv``."""
    lines = Path(manifest).read_text().splitlines()
    commit = ""
    if lines and lines[0].startswith("#") and "commit" in lines[0]:
        commit = lines[0].split("commit", 1)[1].split(":")[0].strip()
    entries = []
    for ln in lines:
        if not ln.strip() or ln.startswith("#"):
            continue
        path, size, sha = ln.split("\t")
        g = group_of(path)
        if g is not None:
            entries.append(Entry(g, path, int(size), sha))
    return Registry(commit, tuple(entries))


def load_registry(path: str | Path | None = None) -> Registry:
    """The registry shipped with the package (or one in the same format at ``path``)."""
    commit, entries = "", []
    for ln in Path(path or _REGISTRY_FILE).read_text().splitlines():
        if ln.startswith("# commit\t"):
            commit = ln.split("\t", 1)[1].strip()
        elif ln.strip() and not ln.startswith("#"):
            g, p, size, sha = ln.split("\t")
            entries.append(Entry(g, p, int(size), sha))
    return Registry(commit, tuple(entries))


# ---------------------------------------------------------------------------- where
def shared_dir() -> Path:
    """The shared folder beside the checkout (it may not exist)."""
    env = os.environ.get("SPIKENAV_SHARED")
    if env:
        return Path(env)
    return (
        Path(__file__).resolve().parents[4].parent / "shared"
    )  # src/spikenav/formats/authors/data.py -> <checkout>/..


def data_home(directory: str | Path | None = None) -> Path:
    """Where fetched files live: ``directory``, else ``SPIKENAV_DATA``, else pooch's OS cache."""
    if directory:
        return Path(directory)
    env = os.environ.get("SPIKENAV_DATA")
    if env:
        return Path(env)
    import pooch

    return Path(pooch.os_cache("spikenav")) / "aldrich"


@dataclass(frozen=True)
class Located:
    """An item of the authors' data: its path and where it came from (``fetched`` or ``shared``)."""

    path: Path
    source: str


def _present(p: Path) -> bool:
    if p.is_file():
        return True
    return p.is_dir() and any(q.is_file() for q in p.iterdir())


def locate(item: str, directory: str | Path | None = None) -> Located | None:
    """Path and source of ``item`` (a key of :data:`ITEMS`): fetched first, then ``../shared``."""
    fetched, shared = ITEMS[item]
    p = data_home(directory) / fetched
    if _present(p):
        return Located(p, "fetched")
    p = shared_dir() / "data" / "aldrich" / shared
    if _present(p):
        return Located(p, "shared")
    return None


def sources(directory: str | Path | None = None) -> dict[str, dict]:
    """Every item found: ``{item: {"path": str, "source": "fetched"|"shared"}}`` (for reports)."""
    out = {}
    for item in ITEMS:
        loc = locate(item, directory)
        if loc is not None:
            out[item] = {"path": str(loc.path), "source": loc.source}
    return out


def aldrich_dir() -> Path | None:
    """The folder holding the learned network ``fixed_wgts.pkl`` (fetched, else shared), or None."""
    loc = locate("network")
    return loc.path.parent if loc is not None else None


def missing(groups: Iterable[str] | None = None, directory: str | Path | None = None) -> list[Entry]:
    """Registry entries not yet fetched (by presence and size; ``fetch`` checks the hashes)."""
    home = data_home(directory)
    out = []
    for e in load_registry().select(groups):
        p = home / e.path
        if not (p.is_file() and p.stat().st_size == e.size):
            out.append(e)
    return out


# ---------------------------------------------------------------------------- fetch
@dataclass
class FetchResult:
    """What :func:`fetch` did: the data root, the files it downloaded, those already present, and bytes downloaded."""

    root: Path
    downloaded: list[str] = field(default_factory=list)
    present: list[str] = field(default_factory=list)
    bytes_downloaded: int = 0


def fetch(
    groups: Iterable[str] | None = None,
    directory: str | Path | None = None,
    base_url: str | None = None,
    timeout: float = 30.0,
    advance: Callable[[int], None] | None = None,
    on_file: Callable[[Entry, bool], None] | None = None,
    registry: Registry | None = None,
    min_rate: float | None = None,
) -> FetchResult:
    """Download the release files of ``groups`` (all by default) into :func:`data_home`.

    Files already there with the right sha256 are not downloaded again; any other file at a
    target is left alone and refused. Every download is bounded by the registry
    (:mod:`spikenav._util.download`: the registered size, a deadline, a minimum rate, no redirect
    to another host), goes to a temporary file and is moved into place only when its sha256
    matches.

    Parameters
    ----------
    groups : iterable of str, optional
        Some of :data:`GROUPS`.
    directory : path, optional
        Where to store the files (default :func:`data_home`).
    base_url : str, optional
        Replaces everything before the file's path in
        ``https://raw.githubusercontent.com/bainro/jackal_melodic/<commit>/<path>``.
    timeout : float
        Seconds to wait for the server (connect and each read; in (0, 3600]); the first
        unreachable server ends the fetch. Each file must arrive within ``timeout + size /
        min_rate`` seconds.
    min_rate : float, optional
        Lowest average rate in bytes/s (default :data:`spikenav._util.download.MIN_RATE`).
    advance : callable, optional
        Called with the number of bytes downloaded, for a progress bar.
    on_file : callable, optional
        Called ``(entry, downloaded)`` after each file.

    Raises
    ------
    DataUnreachableError
        No connection to the server (nothing more is tried).
    DataHashError
        A file does not match its sha256 (nothing is kept; the message names it).
    DataError
        The server answered with an error for a file (e.g. 404), or a group is unknown.
    """
    from spikenav._util.download import remove_stale_parts

    registry = registry or load_registry()
    entries = registry.select(groups)
    root = data_home(directory)
    base = (base_url or DEFAULT_BASE_URL.format(commit=registry.commit)).rstrip("/") + "/"
    _check_timeout(timeout)
    result = FetchResult(root)
    for folder in sorted({(root / e.path).parent for e in entries}):
        remove_stale_parts(folder, {Path(e.path).name for e in entries})  # left by a killed fetch
    for e in entries:
        target = root / e.path
        if _already_there(target, e):
            result.present.append(e.path)
            if advance:
                advance(e.size)
            if on_file:
                on_file(e, False)
            continue
        _download_entry(base, target, e, timeout, advance, min_rate)
        result.downloaded.append(e.path)
        result.bytes_downloaded += e.size
        if on_file:
            on_file(e, True)
    return result


def _download_entry(
    base: str,
    target: Path,
    e: Entry,
    timeout: float,
    advance: Callable[[int], None] | None,
    min_rate: float | None,
) -> None:
    """Download one registry file into ``target``, the download's failures as DataErrors."""
    from spikenav._util.download import DownloadError, HashMismatch, Unreachable, download

    try:
        download(
            base + e.path,
            target,
            e.size,
            e.sha256,
            timeout=timeout,
            advance=advance,
            **({"min_rate": min_rate} if min_rate else {}),
        )
    except Unreachable as exc:
        raise DataUnreachableError(f"could not reach {base} ({exc})") from None
    except HashMismatch:
        raise DataHashError(
            f"{e.path} does not match its sha256 in the registry; nothing was kept ({target} not written)"
        ) from None
    except DownloadError as exc:
        raise DataError(f"could not download {e.path}: {exc}") from None
    except OSError as exc:
        raise DataError(f"cannot write {target}: {exc.strerror or exc}") from None


#: Longest --timeout accepted (seconds): an hour per socket operation is already no deadline.
MAX_TIMEOUT_S = 3600.0


def _check_timeout(timeout) -> None:
    import math

    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and 0 < timeout <= MAX_TIMEOUT_S):
        raise DataError(f"the timeout must be a number of seconds in (0, {MAX_TIMEOUT_S:.0f}], got {timeout!r}")


def _already_there(target: Path, e: Entry) -> bool:
    """True when ``target`` is the registered file; refused when something else is there (never replaced)."""
    import hashlib
    import stat

    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return False
    if not stat.S_ISREG(st.st_mode):  # a FIFO, device, folder or symlink: stat only, never opened
        raise DataError(f"{target} exists and is not a regular file; move it away to fetch {e.path}")
    if st.st_size == e.size:
        digest = hashlib.sha256()
        with open(target, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
        if digest.hexdigest() == e.sha256:
            return True
    raise DataError(
        f"{target} exists and is not the registered {e.path} (size or sha256 differ); "
        "it is left as it is: move it away to fetch the file again"
    )
