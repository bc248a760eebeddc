"""One bounded HTTP download: a file whose size and sha256 are known before it is asked for.

The server is not trusted. :func:`download` stops

* at the registered size: a ``Content-Length`` above it is refused before the body is read,
  and a body that runs past it is cut at ``size + 1`` bytes (an endless body costs at most that);
* at an overall deadline, ``timeout + size / min_rate`` seconds after it started, and when
  the average rate since the first byte falls below ``min_rate`` after ``timeout`` seconds (a
  body that drips one byte at a time ends there, not never); every socket operation also
  waits at most ``timeout`` seconds, so the deadline is overrun by at most that;
* at a redirect to another host (same-host redirects are followed, at most 5).

The body goes to a temporary file beside the target (``.NAME.XXXXXXXX.part``, the name cut
short for long targets) and is moved into place only when its size and sha256 match. The
temporary file is removed on every exit path (errors, Ctrl-C, SIGTERM); after a SIGKILL it
stays, and :func:`remove_stale_parts` removes it on the next fetch (names of that form only).
A file already at the target is never replaced nor deleted: the caller checks it first.
"""

from __future__ import annotations

import hashlib
import os
import re
import signal
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import urljoin, urlsplit

from spikenav._util.outpath import discard_partial, make_dirs
from spikenav.core.errors import SpikenavError

#: Lowest average rate a download may keep after its first ``timeout`` seconds (bytes/s).
MIN_RATE = 16 * 1024
#: Most same-host redirects followed.
MAX_REDIRECTS = 5
_CHUNK = 64 * 1024
_PART_RE = re.compile(r"^\.(?P<name>.+?)~?\.[A-Za-z0-9_]{8}\.part$")


class DownloadError(SpikenavError):
    """The server sent something other than the registered file (the message says what)."""


class Unreachable(DownloadError):
    """No connection to the server (refused, DNS, connect or read timed out)."""


class HashMismatch(DownloadError):
    """The body had the registered size but not its sha256; nothing was kept."""


@contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt while downloading, so the ``finally`` removing the temp runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _part_prefix(target: Path) -> str:
    name = target.name
    return f".{name}." if len(os.fsencode(name)) <= 200 else f".{name[:32]}~."


def remove_stale_parts(folder: Path, names: set[str]) -> list[Path]:
    """Remove ``.NAME.XXXXXXXX.part`` files a killed download of one of ``names`` left in ``folder``."""
    removed: list[Path] = []
    if not folder.is_dir():
        return removed
    for p in folder.glob(".*.part"):
        m = _PART_RE.match(p.name)
        if m and any(n == m.group("name") or n.startswith(m.group("name")) for n in names):
            if p.is_file() and not p.is_symlink():
                p.unlink(missing_ok=True)
                removed.append(p)
    return removed


def _open(session, url: str, timeout: float):
    """GET ``url``, following same-host redirects only."""
    import requests

    host = urlsplit(url)[:2]
    for _ in range(MAX_REDIRECTS + 1):
        try:
            resp = session.get(url, stream=True, timeout=timeout, allow_redirects=False)
        except (requests.exceptions.ConnectionError, requests.exceptions.Timeout) as exc:
            raise Unreachable(f"could not reach {url} ({type(exc).__name__})") from None
        except requests.exceptions.RequestException as exc:
            raise DownloadError(f"could not download {url}: {type(exc).__name__}") from None
        if resp.is_redirect:
            nxt = urljoin(url, resp.headers.get("Location", ""))
            resp.close()
            if urlsplit(nxt)[:2] != host:
                raise DownloadError(f"{url} redirects to another host ({urlsplit(nxt).netloc or nxt}); refused")
            url = nxt
            continue
        if resp.status_code != 200:
            resp.close()
            raise DownloadError(f"HTTP {resp.status_code} from {url}")
        return resp
    raise DownloadError(f"{url}: more than {MAX_REDIRECTS} redirects")


def _receive(resp, fh, size: int, timeout: float, min_rate: float, advance) -> str:
    """Copy the body into ``fh`` within the bounds; return its sha256."""
    import requests

    declared = resp.headers.get("Content-Length")
    if declared is not None and (not declared.strip().isdigit() or int(declared) > size):
        raise DownloadError(f"the server announces {declared[:30]} bytes, the registry {size}")
    start = time.monotonic()
    deadline = start + timeout + size / min_rate
    digest, got = hashlib.sha256(), 0
    try:
        while True:
            # read1: whatever has arrived (at most one socket wait of ``timeout``), so a body that
            # drips is seen byte by byte and the deadline is checked between reads
            chunk = resp.raw.read1(_CHUNK, decode_content=True)
            if not chunk:
                break
            got += len(chunk)
            if got > size:
                raise DownloadError(f"the server sent more than the registered {size} bytes")
            fh.write(chunk)
            digest.update(chunk)
            if advance:
                advance(len(chunk))
            now = time.monotonic()
            if now > deadline or (now - start > timeout and got / (now - start) < min_rate):
                raise DownloadError(
                    f"too slow: {got} of {size} bytes in {now - start:.0f} s "
                    f"(at least {min_rate / 1024:.0f} kB/s, all within {deadline - start:.0f} s)"
                )
    except (requests.exceptions.ConnectionError, requests.exceptions.Timeout) as exc:
        raise Unreachable(f"the connection failed after {got} of {size} bytes ({type(exc).__name__})") from None
    except requests.exceptions.RequestException as exc:
        raise DownloadError(f"the download failed after {got} of {size} bytes ({type(exc).__name__})") from None
    if got != size:
        raise DownloadError(f"the server sent {got} bytes, the registry says {size}")
    return digest.hexdigest()


def download(
    url: str,
    target: Path,
    size: int,
    sha256: str,
    timeout: float = 30.0,
    min_rate: float = MIN_RATE,
    advance=None,
    session=None,
) -> None:
    """Download ``url`` to ``target`` (which must not exist) within the bounds of the module notes.

    Raises
    ------
    Unreachable, HashMismatch, DownloadError
        Nothing is left at ``target`` nor beside it.
    """
    import requests

    target = Path(target)
    session = session or requests.Session()
    tmp = None
    with _sigterm_as_interrupt():
        created = make_dirs(target.parent)
        try:
            fd, tmp = tempfile.mkstemp(prefix=_part_prefix(target), suffix=".part", dir=target.parent)
            with os.fdopen(fd, "wb") as fh, _open(session, url, timeout) as resp:
                digest = _receive(resp, fh, size, timeout, min_rate, advance)
                fh.flush()
                os.fsync(fh.fileno())
            if digest != sha256:
                raise HashMismatch(f"the downloaded body does not match its sha256 (got {digest[:12]}...)")
            if os.path.lexists(target):  # appeared meanwhile: not ours to replace
                raise DownloadError(f"{target} appeared while downloading; left as it is")
            os.replace(tmp, target)
            tmp = None
        finally:
            if tmp is not None:
                discard_partial(tmp, created)
