"""Clock and statistics: ``time.perf_counter_ns``, warm-up, repeats, median and spread."""

from __future__ import annotations

import importlib
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

T = TypeVar("T")


@dataclass
class Stats:
    """Seconds per call: median, inter-quartile spread, extremes, number of repeats."""

    median: float
    q1: float
    q3: float
    min: float
    max: float
    repeats: int

    def to_dict(self) -> dict:
        """Return the statistics as a JSON-able dict with ``_s`` (seconds) keys."""
        return {
            "median_s": self.median,
            "q1_s": self.q1,
            "q3_s": self.q3,
            "min_s": self.min,
            "max_s": self.max,
            "repeats": self.repeats,
        }

    @property
    def spread(self) -> float:
        """Inter-quartile range relative to the median."""
        return (self.q3 - self.q1) / self.median if self.median > 0 else 0.0


def measure(
    fn: Callable[[], object], repeats: int = 7, warmup: int = 1, per: int = 1, setup: Callable[[], object] | None = None
) -> Stats:
    """Time ``fn()`` ``repeats`` times after ``warmup`` untimed calls.

    ``per``: ``fn`` performs this many operations; times are reported per operation.
    ``setup``: called untimed before every call (e.g. to rebuild a one-shot peer object).
    """
    for _ in range(warmup):
        if setup:
            setup()
        fn()
    samples: list[float] = []
    for _ in range(max(1, repeats)):
        if setup:
            setup()
        t0 = time.perf_counter_ns()
        fn()
        samples.append((time.perf_counter_ns() - t0) / 1e9 / per)
    return stats_of(samples)


def stats_of(samples: Iterable[float]) -> Stats:
    """The :class:`Stats` of per-call times in seconds."""
    a = np.asarray(list(samples), np.float64)
    return Stats(
        float(np.median(a)),
        float(np.percentile(a, 25)),
        float(np.percentile(a, 75)),
        float(a.min()),
        float(a.max()),
        len(a),
    )


def balanced_orders(n: int) -> list[list[int]]:
    """Orders of ``n`` sides in which each side comes right after each other side equally often:
    the rows of a balanced (Williams) Latin square, ``n`` rows for even ``n``, ``2n`` (the rows
    and their reverses) for odd ``n``; every side is also first equally often.
    """
    if n <= 1:
        return [list(range(n))]
    first, lo, hi = [0], 1, n - 1
    while lo <= hi:  # 0, 1, n-1, 2, n-2, ...: every difference between neighbours occurs once
        first.append(lo)
        lo += 1
        if lo <= hi:
            first.append(hi)
            hi -= 1
    rows = [[(v + r) % n for v in first] for r in range(n)]
    return rows if n % 2 == 0 else rows + [row[::-1] for row in rows]


class Interleaved(dict[str, Stats]):
    """``{side: Stats}`` of :func:`measure_interleaved`, with each side's raw per-round times in
    :attr:`samples` (for :func:`paired_ratio`).
    """

    def __init__(self, stats: dict[str, Stats], samples: dict[str, npt.NDArray[np.float64]]):
        super().__init__(stats)
        self.samples = samples


def measure_interleaved(
    fns: dict[str, Callable[..., object]],
    repeats: int = 7,
    warmup: int = 1,
    per: int = 1,
    chunks: Iterable[object] | None = None,
) -> Interleaved:
    """Time several functions in the same rounds, in turn, so that load on a shared machine
    affects every side alike; ``{name: Stats}`` per operation, and the raw per-round times in
    ``.samples`` (see :func:`paired_ratio`).

    With ``chunks`` (a sequence of arguments), each function is called as ``fn(chunk)``; a round
    runs every chunk on every side in turn, and a side's round time is the sum over the chunks:
    the sides alternate every few milliseconds, so that they meet the same load. The order of
    the sides changes chunk by chunk along a balanced Latin square (:func:`balanced_orders`), so
    each side runs right after each other side equally often: a side that always followed the
    same peer would always meet that peer's cache state (a rotation of one order does not do
    this: it keeps every side behind the same neighbour). The garbage collector is off while a
    side runs (collected before each round), as :mod:`timeit` does.
    """
    import gc

    calls: list[object] = [None] if chunks is None else list(chunks)

    def run(fn: Callable[..., object], c: object) -> object:
        return fn() if chunks is None else fn(c)

    for _ in range(warmup):
        for fn in fns.values():
            for c in calls:
                run(fn, c)
    samples: dict[str, list[float]] = {k: [] for k in fns}
    enabled = gc.isenabled()
    clock = time.perf_counter_ns
    try:
        for _ in range(max(1, repeats)):
            gc.collect()
            gc.disable()  # as timeit does: a collection triggered by one side would be timed on it
            acc = dict.fromkeys(fns, 0)
            items = list(fns.items())
            orders = balanced_orders(len(items))
            for i, c in enumerate(calls):
                for j in orders[i % len(orders)]:
                    k, fn = items[j]
                    t0 = clock()
                    run(fn, c)
                    acc[k] += clock() - t0
            for k in fns:
                samples[k].append(acc[k] / 1e9 / per)
            if enabled:
                gc.enable()
    finally:
        if enabled:
            gc.enable()
    return Interleaved({k: stats_of(v) for k, v in samples.items()}, {k: np.asarray(v) for k, v in samples.items()})


def paired_ratio(stats: Interleaved, a: str, b: str) -> float:
    """Median over rounds of ``a``'s time / ``b``'s time in the *same* round (from
    :func:`measure_interleaved`): a drift of the machine's load between rounds cancels.
    """
    s = stats.samples
    return float(np.median(s[a] / s[b]))


def timed(fn: Callable[[], T]) -> tuple[T, float]:
    """Run once; returns ``(result, seconds)``."""
    t0 = time.perf_counter_ns()
    out = fn()
    return out, (time.perf_counter_ns() - t0) / 1e9


def _numpy_config() -> dict[str, str | list[str]]:
    try:
        cfg = np.show_config(mode="dicts")
    except TypeError:  # numpy < 1.25
        return {}
    out: dict[str, str | list[str]] = {}
    deps: Mapping[str, Any] = cfg.get("Build Dependencies", {})
    for key in ("blas", "lapack"):
        d = deps.get(key, {})
        if d:
            out[key] = f"{d.get('name', '?')} {d.get('version', '')}".strip()
    simd = cfg.get("SIMD Extensions", {})
    if simd:
        out["simd_baseline"] = list(simd.get("baseline", []))
        out["simd_found"] = list(simd.get("found", []))
    return out


def machine_info() -> dict:
    """What ran: interpreter, CPU, numpy/numba kernels and threading, peer versions."""
    import numba
    import scipy

    info: dict[str, Any] = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "numpy": np.__version__,
        "numpy_config": _numpy_config(),
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "numba_threads": int(numba.config.NUMBA_NUM_THREADS),
        "numba_threading_layer": _threading_layer(),
        "numba_cpu": numba.config.CPU_NAME or "host",
    }
    try:
        llvm = importlib.import_module("llvmlite.binding")  # numba's compiler; it ships no type information

        info["llvm"] = ".".join(map(str, llvm.llvm_version_info))
    except Exception:  # pragma: no cover
        pass
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu_model"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    from spikenav.bench import peers

    info["peers"] = peers.versions()
    return info


def _threading_layer() -> str:
    import numba

    try:
        return numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        from spikenav.swp.event import engine

        engine.batch_waves(np.array([0, 1, 2]), np.array([1, 0]), np.array([1, 1]), np.array([0, 1]))
        try:
            return numba.threading_layer()
        except ValueError:
            return "unknown"
