"""Helpers for the reproduction tests: synthetic networks and route logs (no shared data)."""

from __future__ import annotations

import math
import os
import pickle
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ["SPIKENAV_SHARED"]) if os.environ.get("SPIKENAV_SHARED") else REPO.parent / "shared"
ALDRICH = SHARED / "data" / "aldrich"


def shared(rel: str = "") -> Path:
    """A path under ../shared/data/aldrich, or skip the test when ../shared is absent."""
    p = ALDRICH / rel
    if not SHARED.is_dir() or not p.exists():
        pytest.skip(f"../shared not present: {p} is needed (the authors' released data)")
    return p


ORIGIN = (33.6462, -117.8432)


def write_network_pickle(path: Path, rows: int = 4, cols: int = 4, weight=None, removed=()) -> Path:
    """A network pickle in the authors' documented format, from builtins only.

    ``[map_size, n_layers, points, cells]``; ``cells[k] = [id, (lat, lon), {nb: [6 floats]},
    delay_buffers, visits]``; 8-neighbour grid, 5 m spacing. ``weight(r, c, r2, c2)`` returns
    the 6 layer values of edge (r, c) -> (r2, c2) (default all 1.0).
    """
    weight = weight or (lambda r, c, r2, c2: [1.0] * 6)
    cells_rc = [(r, c) for r in range(rows) for c in range(cols) if (r, c) not in set(removed)]
    ids = {rc: k for k, rc in enumerate(cells_rc)}
    points = {}
    for rc, k in ids.items():
        points[rc] = k
        points[k] = rc
    dlat = 5.0 / 111_195.0
    dlon = dlat / math.cos(math.radians(ORIGIN[0]))
    cells = []
    for (r, c), k in ids.items():
        w = {}
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nb = (r + dr, c + dc)
                if (dr or dc) and nb in ids:
                    w[ids[nb]] = [float(x) for x in weight(r, c, nb[0], nb[1])]
        cells.append([k, (ORIGIN[0] - r * dlat, ORIGIN[1] + c * dlon), w, {}, 0])
    path.write_bytes(pickle.dumps([[rows, cols], 6, points, cells]))
    return path


def record(seconds, readings, amps, blocked, ticks, slope, n_slope):
    return [seconds, readings, amps, blocked, ticks, slope, n_slope]


def write_log(directory: Path, name: str, waypoints, records=None, second_line: str | None = None) -> Path:
    """Write a route log; ``second_line`` overrides the records line verbatim."""
    if records is None:
        records = [record(0.0, 0, 0.0, 0, 0, 0.0, 0)] + [
            record(10.0 + k, 200 + k, 50.0 + k, k % 3, 100, 80.0 + k, 1000) for k in range(len(waypoints) - 1)
        ]
    line2 = repr(records) if second_line is None else second_line
    p = directory / name
    p.write_text(repr(list(waypoints)) + "\n" + line2 + "\n")
    return p
