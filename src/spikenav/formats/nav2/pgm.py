"""Binary 8-bit PGM (``P5``, maxval 255), the format map_saver writes, read straight into a buffer.

Such a file is a short text header and then one byte per pixel, row by row: reading it is one
``read``, without Pillow's decoder and its copy of the image (what Pillow returns for it is
these bytes, mode ``L``). Anything else (other maxvals, ``P2`` text, other formats) returns
None and is left to Pillow.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

_WHITESPACE = b" \t\n\r\v\f"
_HEADER_MAX = 4096


def _header(head: bytes) -> tuple[int, int, int, int] | None:
    """``(width, height, maxval, offset of the first pixel)`` of a P5 header, None if it is not one."""
    if not head.startswith(b"P5"):
        return None
    fields: list[int] = []
    i, n = 2, len(head)
    while len(fields) < 3:
        if i >= n:
            return None
        if head[i] in _WHITESPACE:
            i += 1
        elif head[i] == ord("#"):  # a comment runs to the end of its line
            end = head.find(b"\n", i)
            if end < 0:
                return None
            i = end + 1
        else:
            j = i
            while j < n and head[j] not in _WHITESPACE and head[j] != ord("#"):
                j += 1
            token = head[i:j]
            if not token.isdigit() or j >= n or head[j] not in _WHITESPACE:
                return None  # the maxval is followed by exactly one whitespace byte
            fields.append(int(token))
            i = j
    return fields[0], fields[1], fields[2], i + 1


def read_pgm(path: Path, check_size: Callable[[int, int], None]) -> tuple[int, int, bytes] | None:
    """``(width, height, pixels)`` of an 8-bit P5 file (``width * height`` bytes, row-major),
    None for any other file; ``check_size(width, height)`` is called before the pixels are read.
    Raises EOFError when the pixels are cut short.
    """
    with open(path, "rb") as fh:
        h = _header(fh.read(_HEADER_MAX))
        if h is None or h[2] != 255 or h[0] < 1 or h[1] < 1:
            return None
        w, hgt, _, offset = h
        check_size(w, hgt)
        fh.seek(offset)
        buf = fh.read(w * hgt)  # one copy from the page cache (a bytearray would be zero-filled first)
        if len(buf) != w * hgt:
            raise EOFError(f"the image holds fewer than its {w}x{hgt} pixels")
    return w, hgt, buf
