"""Messages filled with distinct values from ``rosbags``' Jazzy definitions (independent of ours)."""

from __future__ import annotations

import dataclasses

import numpy as np

_NP = {
    "bool": np.bool_,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}


class Counter:
    def __init__(self, seed: int = 1):
        self.k = seed

    def value(self, base: str):
        self.k += 1
        k = self.k
        if base == "string":
            return f"s{k}-é"
        if base == "bool":
            return k % 2 == 0
        if base.startswith("float"):
            return (k % 97) * 0.25 - 7.5  # exact in float32
        if base.startswith("int"):
            return (k % 100) - 50
        return k % 200


def fill(store, ros_type: str, c: Counter, seq_len: int = 2):
    """A ``rosbags`` message of ``ros_type`` with every field set (sequences of ``seq_len``)."""
    from rosbags.typesys.store import Nodetype

    cls = store.types[ros_type]
    kwargs = {}
    for name, (kind, detail) in store.fielddefs[ros_type][1]:
        kwargs[name] = _value(store, kind, detail, c, seq_len, Nodetype)
    return cls(**kwargs)


def _value(store, kind, detail, c, seq_len, Nodetype):
    if kind == Nodetype.BASE:
        return c.value(detail[0])
    if kind == Nodetype.NAME:
        return fill(store, detail, c, seq_len)
    sub, n = detail
    count = n if kind == Nodetype.ARRAY else seq_len
    if sub[0] == Nodetype.BASE and sub[1][0] != "string":
        return np.array([c.value(sub[1][0]) for _ in range(count)], dtype=_NP[sub[1][0]])
    return [_value(store, sub[0], sub[1], c, seq_len, Nodetype) for _ in range(count)]


def same_fields(theirs, ours, path: str = "msg") -> list[str]:
    """Field paths where a rosbags message and one of ours differ (by field name)."""
    diffs = []
    for name in (
        f.name for f in dataclasses.fields(theirs) if f.name != "__msgtype__" and not f.name.isupper()
    ):  # constants are upper case
        a, b = getattr(theirs, name), getattr(ours, name, "<missing>")
        if hasattr(a, "__dataclass_fields__"):
            diffs += same_fields(a, b, f"{path}.{name}")
        elif isinstance(a, np.ndarray):
            if list(a.tolist()) != list(b if not isinstance(b, bytes) else list(b)):
                diffs.append(f"{path}.{name}")
        elif isinstance(a, list):
            if len(a) != len(b):
                diffs.append(f"{path}.{name}")
            else:
                for i, (x, y) in enumerate(zip(a, b)):
                    diffs += (
                        same_fields(x, y, f"{path}.{name}[{i}]")
                        if hasattr(x, "__dataclass_fields__")
                        else ([] if x == y else [f"{path}.{name}[{i}]"])
                    )
        elif a != b:
            diffs.append(f"{path}.{name}")
    return diffs
