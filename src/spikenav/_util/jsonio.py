"""JSON helpers: numpy scalars and arrays become plain numbers and lists; bounded parsing.

Encoding of non-finite numbers: :func:`dumps` writes ``NaN``, ``Infinity`` and ``-Infinity``
(Python's JSON dialect), which :func:`loads_bounded` reads back.
"""

from __future__ import annotations

import json
import re

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_JSON_BYTES, MAX_JSON_DEPTH


class JSONFormatError(SpikenavError, ValueError):
    """A JSON document that is too large, too deep, not UTF-8 or not JSON."""


def json_default(o):
    """``default=`` hook for :func:`json.dumps`."""
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps(obj, **kw) -> str:
    return json.dumps(obj, default=json_default, **kw)


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_BRACKET = re.compile(r"[\[\]{}]")


def json_depth(text: str) -> int:
    """Deepest bracket nesting of JSON ``text`` (brackets inside strings ignored), in linear time."""
    depth = deepest = 0
    for m in _BRACKET.finditer(_STRING.sub("", text)):
        if m.group() in "[{":
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth -= 1
    return deepest


def loads_bounded(
    data: bytes | str, max_bytes: int = MAX_JSON_BYTES, max_depth: int = MAX_JSON_DEPTH, what: str = "JSON"
):
    """Parse JSON after checking its size and nesting depth.

    Parameters
    ----------
    data : bytes or str
        UTF-8 bytes or text.
    max_bytes, max_depth : int
        Limits (:mod:`spikenav.core.limits`).
    what : str
        Name of the document, for messages.

    Raises
    ------
    JSONFormatError
        Too large, too deep, not UTF-8, or not JSON.
    """
    if len(data) > max_bytes:
        raise JSONFormatError(f"{what} is {len(data)} bytes, over the limit of {max_bytes}")
    if isinstance(data, (bytes, bytearray)):
        try:
            data = bytes(data).decode("utf-8")
        except UnicodeDecodeError:
            raise JSONFormatError(f"{what} is not UTF-8") from None
    if json_depth(data) > max_depth:
        raise JSONFormatError(f"{what} nests deeper than {max_depth} levels")
    try:
        return json.loads(data)
    except (ValueError, RecursionError) as exc:
        raise JSONFormatError(f"{what} is not valid JSON ({exc})") from None
