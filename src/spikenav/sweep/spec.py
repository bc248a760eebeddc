"""Sweep specifications: a TOML file naming the axes and the experiments; its cells, in order.

Format (``SPEC.toml``, one ``[sweep]`` table)::

    [sweep]
    experiments = ["table2", "table1", "adaptation"]   # any of these, at least one
    # axes: each a non-empty list; every combination is one cell, in the order written here
    seed = [0, 1]                 # run seed (world + agent streams), int >= 0
    trials = [20]                 # training trials, int >= 1
    tau = [10, 25]                # eligibility time constant, > 0
    delta = [0.5]                 # E-prop learning rate, > 0
    delay_resolution = [1, 10]    # SWP delays round(resolution * cost), int >= 1
    layers = ["current,obstacle,slope,blocked"]   # cost layers planned and scored with
    planners = ["swp,astar,dijkstra"]             # planner sets compared (dijkstra always added)
    grid = [9, 17]                # park grid size (rows = cols), int >= 3
    # settings (scalars, not axes)
    routes = 5                    # Table I routes per cell
    min_grid_distance = 2         # Table II pair distance

An axis left out takes its default (:data:`DEFAULTS`) and is not part of the cell parameters.
A ``layers`` / ``planners`` value is a comma-separated string or a list of names.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from spikenav._util.numbers import is_finite_number
from spikenav._util.outpath import sized_regular_file
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import (
    MAX_DELAY_RESOLUTION,
    MAX_ROUTES,
    MAX_SPEC_BYTES,
    MAX_SWEEP_CELLS,
    MAX_TOML_DEPTH,
    MAX_TRIALS,
)

#: Largest park a sweep cell simulates (grid x grid waypoints; the paper's park is 17 x 17).
MAX_PARK_GRID = 101

EXPERIMENTS = ("table2", "table1", "adaptation")
AXES = ("seed", "trials", "tau", "delta", "delay_resolution", "layers", "planners", "grid")
SETTINGS = {"experiments": None, "routes": 5, "min_grid_distance": 2}
#: Value of an axis a SPEC leaves out (tau, delta: None = the E-prop defaults of
#: :mod:`spikenav.learning.eprop`).
DEFAULTS = {
    "seed": 0,
    "trials": 20,
    "tau": None,
    "delta": None,
    "delay_resolution": 1,
    "layers": ("current", "obstacle", "slope", "blocked"),
    "planners": ("swp", "astar", "rrtstar", "naive", "dijkstra", "dstar_lite"),
    "grid": 17,
}


class SpecError(SpikenavError, ValueError):
    """A sweep SPEC that cannot be read or is not valid."""


def _int(axis, v, lo, hi=2**63 - 1):
    if isinstance(v, bool) or not isinstance(v, int):
        raise SpecError(f"{axis} values are integers, got {v!r}")
    if not lo <= v <= hi:
        raise SpecError(f"{axis} values must be >= {lo} and <= {hi}, got {v}")
    return int(v)


def _positive(axis, v):
    if not is_finite_number(v) or v <= 0:
        raise SpecError(f"{axis} values are positive numbers, got {v!r}")
    return float(v)


def _names(axis, v, known):
    if isinstance(v, str):
        names = [s.strip() for s in v.split(",") if s.strip()]
    elif isinstance(v, list) and all(isinstance(s, str) for s in v):
        names = [s.strip() for s in v]
    else:
        raise SpecError(f"a {axis} value is a comma-separated string or a list of names, got {v!r}")
    if not names:
        raise SpecError(f"a {axis} value names nothing")
    for s in names:
        if s not in known:
            raise SpecError(f"unknown {axis[:-1]} {s!r} in {axis}; choose from {', '.join(known)}")
    if len(set(names)) != len(names):
        raise SpecError(f"a {axis} value repeats a name: {v!r}")
    return names


def _grid(v):
    from spikenav.worlds.park.config import WorldConfigError

    n = _int("grid", v, 3, MAX_PARK_GRID)
    try:
        world_overrides(n)
    except WorldConfigError as exc:
        raise SpecError(f"grid {n}: {exc}") from None
    return n


def world_overrides(grid: int) -> dict:
    """World settings of a ``grid x grid`` park.

    Parameters
    ----------
    grid : int

    Returns
    -------
    dict
        ``WorldConfig`` overrides (empty for the default 17 x 17 park); the root zones are kept
        where they fit in the grid.

    Raises
    ------
    WorldConfigError
        The grid gives an invalid world.
    """
    from spikenav.worlds.park.config import WorldConfig

    if int(grid) == WorldConfig.rows == WorldConfig.cols:
        return {}
    zones = [list(z) for z in WorldConfig.root_zones if z[1] < grid and z[3] < grid]
    overrides = {"rows": int(grid), "cols": int(grid), "root_zones": zones}
    WorldConfig.from_overrides(**{**overrides, "root_zones": tuple(tuple(z) for z in zones)})
    return overrides


def _check_value(axis: str, v):
    from spikenav.core.layers import STANDARD_LAYERS
    from spikenav.planners.base import available

    if axis == "seed":
        return _int(axis, v, 0)
    if axis == "trials":
        return _int(axis, v, 1, MAX_TRIALS)
    if axis == "delay_resolution":
        return _int(axis, v, 1, MAX_DELAY_RESOLUTION)
    if axis in ("tau", "delta"):
        return _positive(axis, v)
    if axis == "layers":
        return _names(axis, v, tuple(STANDARD_LAYERS))
    if axis == "planners":
        return _names(axis, v, tuple(available()))
    return _grid(v)


@dataclass(frozen=True)
class Cell:
    """One point of the sweep: ``params`` (axis -> value, in the SPEC's axis order).

    Parameters
    ----------
    position : int
        Its number in the SPEC's order (last axis varying fastest), from 0.
    params : dict
        Axis -> value.

    Examples
    --------
    >>> from spikenav.sweep import Cell
    >>> cell = Cell(0, {"tau": 10.0, "seed": 0})
    >>> cell.key  # its identity in the store: the parameters' canonical JSON
    '{"seed":0,"tau":10.0}'
    """

    position: int
    params: dict

    @property
    def key(self) -> str:
        """Stable identity: canonical JSON of the parameters."""
        return cell_key(self.params)


def cell_key(params: dict) -> str:
    """Canonical JSON (sorted keys, no spaces) of cell parameters: the cell's identity in the store."""
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class SweepSpec:
    r"""A parsed, validated SPEC: ``axes`` (name -> values, in file order) and ``settings``.

    Built by :func:`parse_spec` or :func:`load_spec`, which check every axis and value.

    Parameters
    ----------
    axes : dict
        Axis name -> list of values, in file order.
    experiments : tuple of str
        What each cell runs after training.
    settings : dict
        The SPEC's other keys (trial counts, world options).
    text : str
        The SPEC as read.

    Examples
    --------
    >>> from spikenav.sweep import parse_spec
    >>> spec = parse_spec('[sweep]\nexperiments = ["table2"]\nseed = [0, 1]\ntau = [10, 25]')
    >>> spec.n_cells, spec.experiments
    (4, ('table2',))
    >>> spec.cells()[1]
    Cell(position=1, params={'seed': 0, 'tau': 25.0})
    """

    axes: dict
    experiments: tuple
    settings: dict = field(default_factory=dict)
    text: str = ""

    @property
    def n_cells(self) -> int:
        """Number of cells (the product of the axis lengths), without building them."""
        return math.prod(len(v) for v in self.axes.values())

    def cells(self) -> list[Cell]:
        """Every combination of the axes (last axis varying fastest), numbered from 0."""
        names = list(self.axes)
        return [Cell(i, dict(zip(names, combo))) for i, combo in enumerate(itertools.product(*self.axes.values()))]

    def canonical(self) -> str:
        """What makes two SPECs the same sweep (axes in order, experiments, settings)."""
        return json.dumps(
            {"axes": self.axes, "experiments": list(self.experiments), "settings": self.settings}, separators=(",", ":")
        )


def parse_spec(text: str, source: str = "SPEC") -> SweepSpec:
    r"""Parse and validate SPEC text.

    Parameters
    ----------
    text : str
        TOML with one ``[sweep]`` table (see the module docstring).
    source : str
        Name used in error messages.

    Returns
    -------
    SweepSpec (axes in file order, each value checked)

    Raises
    ------
    SpecError
        Bad TOML, a missing ``[sweep]`` table, unknown keys, wrong types, empty axes, unknown
        experiments, planners or layers.

    Examples
    --------
    >>> from spikenav.sweep import parse_spec
    >>> parse_spec('[sweep]\nexperiments = ["table2"]\ntau = [10, 25]').axes
    {'tau': [10.0, 25.0]}
    """
    if len(text) > MAX_SPEC_BYTES:
        raise SpecError(f"{source} is {len(text)} characters, over the limit of {MAX_SPEC_BYTES}")
    depth = toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise SpecError(f"{source} nests {depth} levels deep, over the limit of {MAX_TOML_DEPTH}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source} is not valid TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise SpecError(f"{source} nests too deeply") from None
    extra = [k for k in data if k != "sweep"]
    if extra:
        raise SpecError(f"{source}: unknown table or key {extra[0]!r} (everything goes under [sweep])")
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise SpecError(f"{source} has no [sweep] table")
    axes: dict = {}
    settings = {"routes": SETTINGS["routes"], "min_grid_distance": SETTINGS["min_grid_distance"]}
    experiments = None
    for key, value in sweep.items():
        if key == "experiments":
            if not isinstance(value, list) or not value or not all(isinstance(e, str) for e in value):
                raise SpecError("experiments is a non-empty list of names")
            for e in value:
                if e not in EXPERIMENTS:
                    raise SpecError(f"unknown experiment {e!r}; choose from {', '.join(EXPERIMENTS)}")
            if len(set(value)) != len(value):
                raise SpecError("experiments repeats a name")
            experiments = tuple(e for e in EXPERIMENTS if e in value)
        elif key in ("routes", "min_grid_distance"):
            settings[key] = _int(key, value, 1, MAX_ROUTES if key == "routes" else 10**6)
        elif key in AXES:
            if not isinstance(value, list):
                raise SpecError(f"axis {key} is a list of values, got {value!r}")
            if not value:
                raise SpecError(f"axis {key} is empty")
            if len(value) > MAX_SWEEP_CELLS:
                raise SpecError(f"axis {key} has {len(value)} values, over the limit of {MAX_SWEEP_CELLS} cells")
            vals = [_check_value(key, v) for v in value]
            if len({json.dumps(v) for v in vals}) != len(vals):
                raise SpecError(f"axis {key} repeats a value")
            axes[key] = vals
        else:
            raise SpecError(f"unknown key {key!r} in [sweep]; axes: {', '.join(AXES)}; settings: {', '.join(SETTINGS)}")
    if experiments is None:
        raise SpecError("[sweep] needs experiments = [...] (any of table2, table1, adaptation)")
    if not axes:
        raise SpecError(f"[sweep] names no axis; give at least one of {', '.join(AXES)}")
    spec = SweepSpec(axes, experiments, settings, text)
    if spec.n_cells > MAX_SWEEP_CELLS:
        raise SpecError(f"{source} has {spec.n_cells} cells, over the limit of {MAX_SWEEP_CELLS}")
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    r"""Read and validate a SPEC file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    SweepSpec

    Raises
    ------
    SpecError
        Missing or non-UTF-8 file, or an invalid SPEC (see :func:`parse_spec`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from spikenav.sweep import load_spec
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "spec.toml"
    ...     _ = path.write_text('[sweep]\nexperiments = ["table1"]\nseed = [0, 1, 2]\n')
    ...     load_spec(path).n_cells
    3
    """
    path = Path(path)
    sized_regular_file(path, MAX_SPEC_BYTES, SpecError, "no such SPEC file:", label="SPEC ")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"no such SPEC file: {path}") from None
    except UnicodeDecodeError:
        raise SpecError(f"{path} is not UTF-8 text") from None
    return parse_spec(text, str(path))


_TOML_STRING = re.compile(r'"""[\s\S]*?"""' r"|'''[\s\S]*?'''" r'|"(?:[^"\\\n]|\\.)*"' r"|'[^'\n]*'" r"|#[^\n]*")
_TOML_BRACKET = re.compile(r"[\[\]{}]")


def toml_depth(text: str) -> int:
    """Deepest nesting in TOML ``text``, in linear time, strings and comments ignored: arrays
    and inline tables (``tomllib`` recurses into them) and dotted keys or table headers
    (``a.b.c = 1``; ``tomllib`` is quadratic in their length: a 50 000-part key took 3 GB).
    """
    stripped = _TOML_STRING.sub('""', text)
    depth = deepest = 0
    for m in _TOML_BRACKET.finditer(stripped):
        if m.group() in "[{":
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth = max(0, depth - 1)
    for m in _TOML_KEY.finditer(stripped):
        deepest = max(deepest, m.group().count(".") + 1)
    return deepest


#: A key before ``=`` (possibly dotted), or a table header: where dotted keys live.
_TOML_KEY = re.compile(r"[^=,{}\[\]\n]*=|^[ \t]*\[\[?[^\]\n]*\]", re.MULTILINE)
