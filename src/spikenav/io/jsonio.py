"""JSON helpers: numpy scalars and arrays become plain numbers and lists."""

from __future__ import annotations

import json

import numpy as np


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
