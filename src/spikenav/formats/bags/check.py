"""Container checks of a bag from outside, before ``rosbags`` reads it.

* **Files**: every path is ``stat``-ed before it is opened; a FIFO, device or socket (as the
  bag, a file in a ROS 2 bag folder, or ``--topics``) is refused, never opened (an ``open`` of
  a FIFO blocks until a writer comes).
* **ROS 2 SQLite** (``.db3``): opened read-only and immutable (``mode=ro&immutable=1``) with
  the temp store in memory and capped (``temp_store=MEMORY``, ``cache_size``; a temp database
  of at most :data:`MAX_SQLITE_TEMP_PAGES` pages), a progress handler that stops any query past
  :data:`SQLITE_DEADLINE_S`, and a schema check: a ``VIEW`` or ``TRIGGER`` is refused (a bag
  never has one; a recursive view as ``message_definitions`` spilled into the temp store
  without end), and the ``messages`` table may hold at most :data:`MAX_BAG_MESSAGES` rows.
* **MCAP**: every record's length is checked against the bytes left in the file before
  anything is read (a chunk length of 2^40 would otherwise be an allocation of 1 TB), then the
  ``mcap`` library reads the file with ``validate_crcs=True``: each chunk's CRC-32 (over its
  uncompressed records) and the data section's CRC in ``DataEnd`` are checked when they are
  written (a CRC of 0 means "not computed", as the format says; rosbags writes chunk CRCs).
* **ROS 1** (``.bag``): every record's header and data lengths are checked against the bytes
  left, and a chunk's ``size`` (its uncompressed length) must equal its data length when it is
  not compressed and stay under :data:`MAX_ROS1_CHUNK_BYTES` when it is. ROS 1 bags carry no
  checksum; a flipped byte inside a message is read as that message (the per-message type
  checks and the robot pipeline's own range checks refuse what cannot be a reading).
"""

from __future__ import annotations

import os
import sqlite3
import struct
import time
from pathlib import Path

from spikenav._util.outpath import regular_input
from spikenav.core.limits import MAX_SPEC_BYTES
from spikenav.formats.bags.topics import BagError

#: Most messages one ROS 2 SQLite bag may hold (a 350-trial run records ~2 million).
MAX_BAG_MESSAGES = 50_000_000
#: Wall-clock seconds any one SQLite check query may run.
SQLITE_DEADLINE_S = 10.0
#: Pages of SQLite's temp store for the check connection (4 KiB pages: 64 MiB).
MAX_SQLITE_TEMP_PAGES = 16_384
#: Largest uncompressed ROS 1 chunk (rosbag writes 768 KiB chunks by default).
MAX_ROS1_CHUNK_BYTES = 256 << 20
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_ROS1_MAGIC = b"#ROSBAG V2.0\n"


def regular_file(path, what: str, max_bytes: int | None = None) -> os.stat_result:
    """``stat`` ``path`` (never opened): a regular file of at most ``max_bytes``, else BagError."""
    return regular_input(path, what, max_bytes, BagError)


def check_bag(path: Path) -> None:
    """Check a bag's files and containers (see module notes); BagError when one fails."""
    if not os.path.lexists(path):
        raise BagError(f"{path}: no such bag")
    if os.path.isdir(path):
        for p in sorted(Path(path).iterdir()):
            if not p.is_dir():
                regular_file(p, "a file of the bag")
            if p.suffix in _CHECKS:
                _checked(_CHECKS[p.suffix], p)
            elif p.name == "metadata.yaml":
                regular_file(p, "bag metadata", MAX_SPEC_BYTES)
        return
    regular_file(path, "bag")
    with open(path, "rb") as fh:
        head = fh.read(16)
    for magic, check in ((_MCAP_MAGIC, check_mcap), (_ROS1_MAGIC, check_ros1), (b"SQLite format 3", check_sqlite)):
        if head.startswith(magic):
            _checked(check, path)


def _checked(check, path: Path) -> None:
    """Run one container check; its refusal reads "PATH: not a readable bag (why)"."""
    try:
        check(path)
    except BagError as exc:
        why = str(exc).removeprefix(f"{path}: ")
        raise BagError(f"{path}: not a readable bag ({why})") from None


# ---------------------------------------------------------------------- SQLite
def check_sqlite(path: Path) -> None:
    """Schema and size of a ROS 2 SQLite bag, read defensively (see module notes)."""
    uri = f"{Path(path).resolve().as_uri()}?mode=ro&immutable=1"
    try:
        db = sqlite3.connect(uri, uri=True)
    except sqlite3.Error as exc:
        raise BagError(f"{path}: not a readable SQLite bag ({exc})") from None
    start = time.monotonic()
    db.set_progress_handler(lambda: int(time.monotonic() - start > SQLITE_DEADLINE_S), 10_000)
    try:
        db.execute("PRAGMA temp_store = MEMORY")
        db.execute(f"PRAGMA cache_size = -{MAX_SQLITE_TEMP_PAGES * 4}")  # KiB
        db.execute("PRAGMA trusted_schema = OFF")
        kinds = db.execute("SELECT type, name FROM sqlite_master WHERE type IN ('view', 'trigger')").fetchall()
        if kinds:
            kind, name = kinds[0]
            raise BagError(f"{path}: a bag has no {kind}s, this one has {kind} {name!r}; refused")
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if "messages" not in tables or "topics" not in tables:
            raise BagError(f"{path}: not a ROS 2 bag (no messages/topics tables)")
        n = db.execute("SELECT count(*) FROM (SELECT 1 FROM messages LIMIT ?)", (MAX_BAG_MESSAGES + 1,)).fetchone()[0]
        if n > MAX_BAG_MESSAGES:
            raise BagError(f"{path}: over {MAX_BAG_MESSAGES} messages")
    except sqlite3.OperationalError as exc:
        why = "took too long" if "interrupt" in str(exc) else str(exc)
        raise BagError(f"{path}: not a readable SQLite bag ({why})") from None
    except sqlite3.DatabaseError as exc:
        raise BagError(f"{path}: not a readable SQLite bag ({exc})") from None
    finally:
        db.close()


# ---------------------------------------------------------------------- MCAP
def check_mcap(path: Path) -> None:
    """Record lengths within the file, then every CRC the file carries (``mcap``, validate_crcs)."""
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        if fh.read(8) != _MCAP_MAGIC:
            raise BagError(f"{path}: not an MCAP file (bad magic)")
        pos = 8
        while pos < size - 8:
            head = fh.read(9)
            if len(head) < 9:
                raise BagError(f"{path}: truncated MCAP record at byte {pos}")
            opcode, length = struct.unpack("<BQ", head)
            if length > size - pos - 9:
                raise BagError(
                    f"{path}: MCAP record at byte {pos} claims {length} bytes, the file has {size - pos - 9} left"
                )
            pos += 9 + length
            fh.seek(pos)
            if opcode == 0x02:  # Footer: the magic follows
                break
    _mcap_crcs(path)


def _mcap_crcs(path: Path) -> None:
    from mcap.exceptions import McapError
    from mcap.records import Message, Statistics
    from mcap.stream_reader import StreamReader

    counts: dict[int, int] = {}
    stats = None
    try:
        with open(path, "rb") as fh:
            for rec in StreamReader(fh, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(rec, Message):
                    counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
                elif isinstance(rec, Statistics):
                    stats = rec
    except (McapError, ValueError, EOFError, struct.error) as exc:
        raise BagError(f"{path}: a damaged MCAP file ({type(exc).__name__}: {str(exc)[:120]})") from None
    except Exception as exc:  # decompressors raise their own kinds on damaged chunks
        raise BagError(f"{path}: a damaged MCAP file ({type(exc).__name__})") from None
    # A flipped byte in a message's header (its channel, its length) shows in the statistics
    # the writer recorded; one in a payload does not when the writer left the CRCs at 0.
    if stats is not None and (
        stats.message_count != sum(counts.values())
        or any(stats.channel_message_counts.get(c, 0) != n for c, n in counts.items())
    ):
        raise BagError(f"{path}: a damaged MCAP file (its messages do not match its statistics record)")


# ---------------------------------------------------------------------- ROS 1
def _ros1_fields(header: bytes) -> dict[bytes, bytes]:
    fields, i = {}, 0
    while i + 4 <= len(header):
        (n,) = struct.unpack_from("<I", header, i)
        i += 4
        if n > len(header) - i:
            raise ValueError("header field runs past its header")
        name, _, value = header[i : i + n].partition(b"=")
        fields[name] = value
        i += n
    return fields


def check_ros1(path: Path) -> None:
    """Every record's lengths within the file; chunk sizes consistent (see module notes)."""
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        fh.seek(len(_ROS1_MAGIC))
        pos = len(_ROS1_MAGIC)
        while pos < size:
            raw = fh.read(4)
            if len(raw) < 4:
                raise BagError(f"{path}: truncated ROS 1 record at byte {pos}")
            (hlen,) = struct.unpack("<I", raw)
            if hlen > size - pos - 8:
                raise BagError(f"{path}: ROS 1 record header at byte {pos} claims {hlen} bytes")
            header = fh.read(hlen)
            (dlen,) = struct.unpack("<I", fh.read(4))
            if dlen > size - pos - 8 - hlen:
                raise BagError(
                    f"{path}: ROS 1 record at byte {pos} claims {dlen} data bytes, {size - pos - 8 - hlen} are left"
                )
            try:
                fields = _ros1_fields(header)
            except ValueError as exc:
                raise BagError(f"{path}: damaged ROS 1 record header at byte {pos} ({exc})") from None
            if fields.get(b"op") == b"\x05":  # a chunk
                _check_chunk(path, pos, fields, dlen)
            pos += 8 + hlen + dlen
            fh.seek(pos)


def _check_chunk(path: Path, pos: int, fields: dict, dlen: int) -> None:
    raw = fields.get(b"size", b"")
    if len(raw) != 4:
        raise BagError(f"{path}: ROS 1 chunk at byte {pos} has no size field")
    (n,) = struct.unpack("<I", raw)
    compression = fields.get(b"compression", b"none")
    if (compression == b"none" and n != dlen) or n > MAX_ROS1_CHUNK_BYTES:
        raise BagError(
            f"{path}: ROS 1 chunk at byte {pos} claims {n} bytes uncompressed "
            f"({compression.decode('ascii', 'replace')}, {dlen} stored)"
        )


_CHECKS = {".db3": check_sqlite, ".mcap": check_mcap}
