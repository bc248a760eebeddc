"""Bounds on sizes a user asks for: past these a run would take weeks, so it is refused at once.

Kept in one light module so the command-line parsers can check arguments before any heavy
import or any work starts.
"""

import math
import re
from collections.abc import Callable
from typing import TypeVar

from spikenav.core.errors import SpikenavError

#: Most trials one training run accepts (the paper ran 350; a million is weeks of simulated driving).
MAX_TRIALS = 1_000_000
#: Most routes one Table I run drives (the paper drove 25 per planner).
MAX_ROUTES = 10_000
#: Largest delay resolution k in ``delay = round(k * cost)``: delays up to 10 000 steps keep
#: every wave short, and a finer resolution changes no route on a 1..10 map (ties aside).
MAX_DELAY_RESOLUTION = 1000

# ---------------------------------------------------------------------- hostile inputs
# Every reader checks these against sizes declared in headers BEFORE it allocates, so a small
# crafted file cannot cost gigabytes or minutes. Each value leaves a wide margin over the
# largest legitimate input.

#: Largest grid (rows x cols) a model or network may declare: 2000 x 2000 cells. The paper's
#: park is 17 x 17; a dense per-cell array of this size is 32 MB, so a 33-byte header can no
#: longer ask for 2 GB (a 16000 x 16000 shape did).
MAX_GRID_CELLS = 4_000_000
#: Largest side of a grid (rows or cols): a 1 x 4 000 000 strip is legal but longer is not.
MAX_GRID_SIDE = 4_000_000
#: Most waypoints in a model: one per grid cell of the largest grid (1000 x 1000 park, 8-connected).
MAX_MODEL_NODES = 1_000_000
#: Most directed edges: 8 per waypoint of the largest model (the 8-neighbourhood).
MAX_MODEL_EDGES = 8 * MAX_MODEL_NODES
#: Most cost layers in a model (the authors' files have 6, we plan with 4).
MAX_LAYERS = 64
#: Largest model file on disk (a 1000 x 1000 park with 4 layers is ~150 MB deflated).
MAX_MODEL_FILE_BYTES = 1 << 30
#: Most bytes decompressed from one model or NPZ file, summed over the members read: a
#: 1000 x 1000 8-connected park with 4 layers needs ~370 MB, so an NPZ "zip bomb" stops here.
MAX_MODEL_UNCOMPRESSED_BYTES = 512 << 20
#: Most members in an NPZ the readers open (a model has 7; truth.npz one per layer).
MAX_NPZ_MEMBERS = 256
#: Largest .npy header (numpy's own default limit; ours are ~120 bytes).
MAX_NPY_HEADER_BYTES = 10_000
#: Largest JSON document read (meta.json, config.json, store meta): meta of the largest model
#: lists a legacy id and a visit count per node, ~16 MB.
MAX_JSON_BYTES = 32 << 20
#: Deepest nesting of a JSON document (ours nest 4 deep); Python's parser recurses, so deep
#: nesting must be refused before parsing.
MAX_JSON_DEPTH = 64
#: Largest authors' network pickle read: the released 17 x 17 networks are 130 kB, a
#: 200 x 200 one would be ~20 MB.
MAX_PICKLE_BYTES = 32 << 20
#: Objects a network pickle may build, as bytes of Python objects per byte of pickle (CPython
#: object sizes, counted by the unpickler as it goes): the released files need 12 (tracemalloc
#: measures a peak of 11x); past 30 the unpickler stops, so no crafted pickle allocates more
#: than ~30x its size, whatever its opcodes.
MAX_PICKLE_ALLOC_FACTOR = 30
#: Deepest nesting of a TOML sweep SPEC (ours nest 3 deep); tomllib recurses.
MAX_TOML_DEPTH = 32
#: Largest sweep SPEC file (ours are a few hundred bytes).
MAX_SPEC_BYTES = 1 << 20
#: Most cells one sweep may have: each trains a run (minutes), so 100 000 cells is months of
#: compute; the count is the product of the axis lengths, checked before any cell is built.
MAX_SWEEP_CELLS = 100_000
#: Largest text field of a store row (a JSON path of the largest model, ~30 MB, is refused
#: well before memory is at risk).
MAX_STORE_TEXT_BYTES = 64 << 20
#: Most terrain samples a MuJoCo heightfield may have. Each sample costs about 40 bytes (our
#: float64 heights and the surface map, MuJoCo's float32 copy and its collision data), so
#: 25 million is about 1 GiB: safe beside other jobs on a 24 GiB machine, and 400x the park's
#: 62 500 samples at 0.5 m. Beyond it a world would swap or be killed rather than fail cleanly.
MAX_HFIELD_CELLS = 25_000_000
#: Largest map (neurons) on which a plan's summary counts the paper's echo re-fires unasked.
#: Counting them replays Eqs. 1-4 with recovery: every neuron re-fires about once per |beta|
#: steps until the goal fires, so the work grows with neurons x goal time (36 s on a
#: 1000 x 1000 map, against 10 ms for the plan); 100 000 neurons take well under a second.
REFIRES_AUTO_MAX_NODES = 100_000

# ---------------------------------------------------------------------- untrusted numbers
# One bounded reader for every number that comes from outside (YAML, JSON, TOML, GeoJSON,
# argv): a size limit before conversion, finite floats only, and a documented range per use.
# Text must be ASCII: ``int("٣")`` is 3 in Python, but a waypoint typed in Arabic-Indic
# digits is refused (one spelling of a number, the one every other tool reads).

#: Most characters of a number given as text (a float needs 24; a 400-digit integer is refused).
MAX_NUMBER_CHARS = 40
#: Largest integer magnitude read from outside (node ids, counts): a signed 64-bit integer.
MAX_INT_ABS = 2**63 - 1
#: Largest float magnitude read from outside: beyond it sums and squares overflow to inf.
MAX_FLOAT_ABS = 1e15
#: A map's metres per pixel (Nav2 ``resolution``): 1 micrometre .. 10 km.
RESOLUTION_RANGE = (1e-6, 1e4)
#: A map origin or a GeoJSON coordinate, in metres (or degrees): within 10 000 km.
COORDINATE_RANGE = (-1e7, 1e7)
#: A cost or layer value of an imported edge.
COST_RANGE = (0.0, 1e9)

_INT_TEXT = re.compile(r"[+-]?[0-9]+\Z")
# YAML 1.2 core schema floats (and ints): 1e-3, .5, +2.0E+3; no inf/nan, no underscores.
_FLOAT_TEXT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")


_N = TypeVar("_N", int, float)


class NumberError(SpikenavError, ValueError):
    """A number from outside that is not a number, too long, not finite, or out of its range."""


def _range_check(value: _N, lo: float, hi: float, what: str) -> _N:
    if value < lo or value > hi:
        raise NumberError(f"{what} must be in [{lo:g}, {hi:g}], got {_show(value)}")
    return value


def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= MAX_NUMBER_CHARS else f"{text[:12]}... ({len(text)} characters)"


def _checked_text(value: str, spelling: re.Pattern[str], what: str, expected: str) -> str:
    """``value`` stripped, when it is short and spelled as ``spelling`` says; else NumberError."""
    text = value.strip()
    if len(text) > MAX_NUMBER_CHARS or not spelling.match(text):
        raise NumberError(f"{what} must be {expected}, got {_show(value)}")
    return text


def bounded_int(value: object, what: str, lo: int = -MAX_INT_ABS, hi: int = MAX_INT_ABS) -> int:
    """An integer from text (ASCII digits only) or from a parsed document (an int, not a bool)."""
    if isinstance(value, str):
        value = int(_checked_text(value, _INT_TEXT, what, "an integer written in ASCII digits"))
    elif isinstance(value, bool) or not isinstance(value, int):
        raise NumberError(f"{what} must be an integer, got {_show(value)}")
    return _range_check(value, lo, hi, what)


def bounded_float(value: object, what: str, lo: float = -MAX_FLOAT_ABS, hi: float = MAX_FLOAT_ABS) -> float:
    """A finite float in ``[lo, hi]`` from text (YAML 1.2 / JSON spelling, ASCII) or a parsed int/float."""
    if isinstance(value, str):
        value = float(_checked_text(value, _FLOAT_TEXT, what, "a number"))
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise NumberError(f"{what} must be a number, got {_show(value)}")
    elif isinstance(value, int):
        if abs(value) > MAX_INT_ABS:
            raise NumberError(f"{what} is too large: {_show(value)}")
        value = float(value)
    if not math.isfinite(value):
        raise NumberError(f"{what} must be finite, got {value!r}")
    return float(_range_check(value, lo, hi, what))


def argparse_float(lo: float, hi: float) -> Callable[[str], float]:
    """Argparse type: a bounded float (``inf``, ``nan``, ``1e999`` refused in one line)."""
    import argparse

    def parse(text: str) -> float:
        try:
            return bounded_float(text, "the value", lo, hi)
        except NumberError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse
