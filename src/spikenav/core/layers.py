"""Per-edge cost layers, their combination into one planning map, and sensor calibration.

Each layer (Nav2 costmap style) owns one float per directed edge, in [1, 10]: the expected cost of entering
the edge's target waypoint from its source, as measured by one sensor. A *query* picks any subset of layers
and combines them at planning time:

1. per edge, sum the chosen layers;
2. rescale min-max over all edges to [1, 10] (as the authors' released analysis does);
3. the SWP delay of an edge is ``round(k * w)`` for delay resolution ``k`` (default 1).

``round`` is numpy's round half to even, which is also Python's ``round()``: the released code rounds with
Python's builtin, and the two agree on every float.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from spikenav.core.arrays import FloatArray, IntArray
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_DELAY_RESOLUTION

COST_MIN = 1.0
COST_MAX = 10.0

#: The paper's three measured costs and the timeout cost, in the order the authors stored them.
STANDARD_LAYERS = ("current", "obstacle", "slope", "blocked")
#: What ``layers=None`` means in a query: the paper plans with all four.
DEFAULT_QUERY = STANDARD_LAYERS


class LayerError(SpikenavError, ValueError):
    """Unknown layer name, wrong shape, or a value outside [1, 10]."""


def rescale(total: npt.ArrayLike, lo: float = COST_MIN, hi: float = COST_MAX) -> FloatArray:
    """Min-max rescale to ``[lo, hi]`` over all entries; a constant map becomes all ``lo``.

    A constant map carries no preference, so every edge gets the least cost: planning on it is planning by
    hop count, which is what an untrained network does.
    """
    t: FloatArray = np.asarray(total, dtype=np.float64)
    if t.size == 0:
        return t.copy()
    tmin, tmax = float(t.min()), float(t.max())
    if not np.isfinite(tmin) or not np.isfinite(tmax):
        raise LayerError("cost layers contain non-finite values")
    if tmax - tmin <= 0.0:
        return np.full_like(t, lo)
    # Clipped because the affine map can round past the ends (10.000000000000002).
    out: FloatArray = np.clip(lo + (hi - lo) * (t - tmin) / (tmax - tmin), lo, hi)
    return out


def to_delays(values: npt.ArrayLike, resolution: int = 1) -> IntArray:
    """Integer SWP delays ``round(resolution * values)`` (half to even), at least 1.

    Raises
    ------
    LayerError
        If ``resolution`` is not an integer in ``[1, MAX_DELAY_RESOLUTION]``.
    """
    if (
        not isinstance(resolution, (int, np.integer))
        or isinstance(resolution, bool)
        or not 1 <= resolution <= MAX_DELAY_RESOLUTION
    ):
        raise LayerError(f"delay resolution must be an integer in [1, {MAX_DELAY_RESOLUTION}], got {resolution!r}")
    d = np.rint(np.asarray(values, dtype=np.float64) * int(resolution)).astype(np.int64)
    return np.maximum(d, 1)


@dataclass(frozen=True, eq=False)
class CostMap:
    """The planning objective shared by every planner: one combined cost per edge.

    Attributes
    ----------
    values : float array, per edge, in [1, 10]
        The rescaled combination; "normalized cost" of a path is the sum of these.
    delays : int array, per edge
        ``round(delay_resolution * values)``: the SWP's axonal delays.
    layers : tuple of str
        The layers that were combined.
    delay_resolution : int

    Examples
    --------
    One query's map, from the layers (:meth:`CostLayers.costmap`):

    >>> from spikenav.core import CostLayers
    >>> layers = CostLayers(4, names=("slope",))
    >>> layers.set("slope", [0, 1], [10.0, 5.5])
    >>> cm = layers.costmap()
    >>> cm.values.tolist(), cm.delays.tolist(), cm.layers
    ([10.0, 5.5, 1.0, 1.0], [10, 6, 1, 1], ('slope',))
    >>> layers.costmap(delay_resolution=2).delays.tolist()
    [20, 11, 2, 2]
    """

    values: FloatArray
    delays: IntArray
    layers: tuple[str, ...]
    delay_resolution: int = 1

    def __post_init__(self) -> None:
        for a in (self.values, self.delays):
            a.setflags(write=False)


def _in_range(v: FloatArray) -> FloatArray:
    if v.size and (not np.all(np.isfinite(v)) or v.min() < COST_MIN or v.max() > COST_MAX):
        raise LayerError("layer values must be finite and within [1, 10]")
    return v


#: Version stamps, unique over every CostLayers of the process (0 is reserved: "being edited").
_STAMPS = itertools.count(1)


class CostLayers:
    """Named per-edge cost layers over one graph's edges.

    The layers own their values (as Nav2's costmap layers do): what :attr:`values` and ``layers[name]``
    return is read-only, and every write goes through :attr:`values`'s setter, ``layers[name] = ...``,
    :meth:`set` or :meth:`edit`. Each write gives the layers a new :attr:`version`, so a model knows in
    O(1) that its cached cost maps and plans are stale (no read of the values per plan).

    Parameters
    ----------
    n_edges : int
        Number of directed edges of the graph the layers belong to.
    names : sequence of str
        Layer names; each starts at 1 everywhere (the paper initialises every delay to 1).

    Raises
    ------
    LayerError
        On a bad layer name, a value outside [1, 10] or of the wrong shape.

    Examples
    --------
    >>> from spikenav.core import CostLayers
    >>> layers = CostLayers(n_edges=3)
    >>> layers.names
    ('current', 'obstacle', 'slope', 'blocked')
    >>> before = layers.version
    >>> layers.set("slope", [2], [7.0])
    >>> layers["slope"].tolist(), layers.version != before
    ([1.0, 1.0, 7.0], True)
    >>> layers.combine(["slope", "obstacle"]).tolist()
    [1.0, 1.0, 10.0]
    >>> layers.set("slope", [0], [11.0])
    Traceback (most recent call last):
    ...
    spikenav.core.layers.LayerError: layer values must be finite and within [1, 10]
    """

    def __init__(self, n_edges: int, names: Sequence[str] = STANDARD_LAYERS) -> None:
        self.n_edges = int(n_edges)
        self._names: list[str] = []
        self._editing = 0
        self._adopt(np.ones((0, self.n_edges), dtype=np.float64))
        for name in names:
            self.add(name)

    def _adopt(self, values: FloatArray) -> None:
        """Own ``values`` (read-only from outside) under a new version."""
        values.setflags(write=False)
        self._values = values
        self._touch()

    def _touch(self) -> None:
        self._stamp = 0 if self._editing else next(_STAMPS)

    @property
    def version(self) -> int:
        """A stamp that changes with every write, unique over all layers of the process.

        0 while an :meth:`edit` block is open: the values may change at any moment, so nothing may be cached.
        """
        return self._stamp

    @property
    def names(self) -> tuple[str, ...]:
        """The layer names, in storage order."""
        return tuple(self._names)

    @property
    def values(self) -> FloatArray:
        """(n_layers, n_edges) array, layer order as ``names``; read-only (see :meth:`edit`).

        Assigning an array of that shape replaces every value (checked like a layer).
        """
        return self._values

    @values.setter
    def values(self, new: npt.ArrayLike) -> None:
        v = np.asarray(new, dtype=np.float64)
        if v.shape != self._values.shape:
            raise LayerError(f"values have shape {self._values.shape} (layers, edges), got {v.shape}")
        self._adopt(np.vstack([self._checked(row) for row in v]) if v.shape[0] else v.copy())

    def set(self, name: str, edges: Any, values: npt.ArrayLike) -> None:
        """Write ``values`` into layer ``name`` at ``edges`` (an index, slice or mask).

        Raises
        ------
        LayerError
            On an unknown layer, or a value that is not finite and within [1, 10].
        """
        i = self.index(name)
        v = _in_range(np.asarray(values, dtype=np.float64))
        with self.edit() as w:
            w[i, edges] = v

    @contextmanager
    def edit(self) -> Iterator[FloatArray]:
        """Write in place: ``with layers.edit() as values: values[i, e] = ...``.

        The writable array is for the block only; on leaving it the layers take a new
        :attr:`version`. Values are not checked (learning writes clipped values in bulk).
        """
        self._editing += 1
        self._touch()
        self._values.setflags(write=True)
        try:
            yield self._values
        finally:
            self._editing -= 1
            if not self._editing:
                self._values.setflags(write=False)
            self._touch()

    def __contains__(self, name: str) -> bool:
        return name in self._names

    def index(self, name: str) -> int:
        """Return the position of layer ``name``; raises LayerError if there is no such layer."""
        try:
            return self._names.index(name)
        except ValueError:
            raise LayerError(
                f"unknown cost layer {name!r}; this model has {', '.join(self._names) or 'none'}"
            ) from None

    def add(self, name: str, values: npt.ArrayLike | None = None) -> None:
        """Add a layer (a user layer is as good as a standard one)."""
        if not isinstance(name, str) or not name or not name.replace("_", "").isalnum():
            raise LayerError(f"layer names are non-empty identifiers, got {name!r}")
        if name in self._names:
            raise LayerError(f"layer {name!r} already exists")
        row = np.ones(self.n_edges) if values is None else self._checked(values)
        self._names.append(name)
        self._adopt(np.vstack([self._values, row[None, :]]))

    def __getitem__(self, name: str) -> FloatArray:
        """One layer's values (read-only; write with ``layers[name] = ...`` or :meth:`set`)."""
        row: FloatArray = self._values[self.index(name)]
        return row

    def __setitem__(self, name: str, values: npt.ArrayLike) -> None:
        if name not in self._names:
            self.add(name, values)
        else:
            row = self._checked(values)
            with self.edit() as w:
                w[self.index(name)] = row

    def _checked(self, values: npt.ArrayLike) -> FloatArray:
        v = np.asarray(values, dtype=np.float64).reshape(-1)
        if v.shape != (self.n_edges,):
            raise LayerError(f"a layer has one value per edge ({self.n_edges}), got {v.shape[0]}")
        return _in_range(v).copy()

    def copy(self) -> CostLayers:
        """Return an independent copy (same names, copied values, a new version stamp)."""
        other = CostLayers(self.n_edges, ())
        other._names = list(self._names)
        other._adopt(self._values.copy())
        return other

    def resolve(self, layers: Iterable[str] | str | None) -> tuple[str, ...]:
        """Normalise a layer selection (None = the paper's four, or all present if absent)."""
        if layers is None:
            chosen = tuple(n for n in DEFAULT_QUERY if n in self._names) or self.names
        elif isinstance(layers, str):
            chosen = tuple(s.strip() for s in layers.split(",") if s.strip())
        else:
            chosen = tuple(layers)
        if not chosen:
            raise LayerError("choose at least one cost layer")
        for n in chosen:
            self.index(n)
        if len(set(chosen)) != len(chosen):
            raise LayerError(f"a layer is chosen twice in {','.join(chosen)}")
        return chosen

    def combine(self, layers: Iterable[str] | str | None = None) -> FloatArray:
        """Sum the chosen layers per edge and rescale over all edges to [1, 10]."""
        idx = [self.index(n) for n in self.resolve(layers)]
        return rescale(self._values[idx].sum(axis=0))

    def costmap(self, layers: Iterable[str] | str | None = None, delay_resolution: int = 1) -> CostMap:
        """The combined map and its integer delays for one query."""
        chosen = self.resolve(layers)
        values = self.combine(chosen)
        return CostMap(values, to_delays(values, delay_resolution), chosen, int(delay_resolution))


@dataclass(frozen=True)
class Calibration:
    """Sensor -> cost mapping from calibration drives: mean +/- 2 sd maps linearly onto [1, 10].

    Readings outside the band are clamped first (the paper clamps outliers). A larger reading always means
    a larger cost. A non-finite reading (NaN, or an infinity from a broken sensor) is no measurement: its
    cost is NaN, which learning skips.

    Raises
    ------
    LayerError
        A non-finite mean, or a negative or non-finite sd or n_sd.

    Examples
    --------
    >>> from spikenav.core import Calibration
    >>> c = Calibration(mean=2.0, sd=0.5)
    >>> c.low, c.high
    (1.0, 3.0)
    >>> c.to_cost(2.5), c.to_cost(100.0)
    (7.75, 10.0)
    >>> c.to_cost([1.0, 2.0, float("nan")]).tolist()
    [1.0, 5.5, nan]
    >>> Calibration.fit([1.0, 2.0, 3.0])
    Calibration(mean=2.0, sd=1.0, n_sd=2.0)
    """

    mean: float
    sd: float
    n_sd: float = 2.0

    def __post_init__(self) -> None:
        if not (
            np.isfinite(self.mean)
            and np.isfinite(self.sd)
            and self.sd >= 0
            and np.isfinite(self.n_sd)
            and self.n_sd >= 0
        ):
            raise LayerError(
                f"calibration needs a finite mean and finite sd, n_sd >= 0, got "
                f"mean={self.mean!r} sd={self.sd!r} n_sd={self.n_sd!r}"
            )

    @classmethod
    def fit(cls, samples: npt.ArrayLike, n_sd: float = 2.0) -> Calibration:
        """Fit a calibration to the mean and sample sd of the finite ``samples``; raises LayerError below two."""
        s = np.asarray(samples, dtype=np.float64)
        s = s[np.isfinite(s)]
        if s.size < 2:
            raise LayerError("calibration needs at least two finite readings")
        return cls(float(s.mean()), float(s.std(ddof=1)), n_sd)

    @property
    def low(self) -> float:
        """The reading mapped to the least cost: ``mean - n_sd * sd``."""
        return self.mean - self.n_sd * self.sd

    @property
    def high(self) -> float:
        """The reading mapped to the greatest cost: ``mean + n_sd * sd``."""
        return self.mean + self.n_sd * self.sd

    @overload
    def to_cost(self, reading: float) -> float: ...
    @overload
    def to_cost(self, reading: npt.ArrayLike) -> float | FloatArray: ...

    def to_cost(self, reading: npt.ArrayLike) -> float | FloatArray:
        """Map readings to costs in [1, 10]; a non-finite reading gives NaN (no measurement)."""
        x = np.asarray(reading, dtype=np.float64)
        span = self.high - self.low
        if span <= 0:
            out = np.where(np.isfinite(x), COST_MIN, np.nan)
        else:
            with np.errstate(invalid="ignore"):
                out = COST_MIN + (COST_MAX - COST_MIN) * (np.clip(x, self.low, self.high) - self.low) / span
            out = np.where(np.isfinite(x), out, np.nan)
        return float(out) if out.ndim == 0 else out

    def to_dict(self) -> dict[str, float]:
        """Return the calibration as a JSON-able dict (``mean``, ``sd``, ``n_sd``)."""
        return {"mean": self.mean, "sd": self.sd, "n_sd": self.n_sd}
