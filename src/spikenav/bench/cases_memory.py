"""Benchmark cases of a large map's memory: peak RSS of the grid engine against pyastar2d's.

Each side runs in a fresh subprocess (``VmHWM``), so that the numbers are of that side alone; what
the runtime (Python, numpy, numba and LLVM with the kernels loaded) takes before the map exists is
measured apart and left out of the ratio.
"""

from __future__ import annotations

from spikenav.bench import peers as peer_mod
from spikenav.bench.cases import skipped
from spikenav.bench.cases_maps import big_side
from spikenav.bench.context import child_json

_MEM_CHILD = r"""
import json, sys
side, seed, who = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]


def peak_kb():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])


import numpy as np
numpy_kb = peak_kb()
if who == "goal":
    import numba  # noqa: F401
    numba_kb = peak_kb()
    from spikenav.swp.grid import GoalLayout, GoalQuery
    GoalQuery(GoalLayout.from_cell_costs(np.ones((4, 4)), 100))(0, 15)  # runtime loaded, kernels compiled
    base = peak_kb()
    cost = np.random.default_rng(seed).integers(1, 11, size=(side, side), dtype=np.int64)
    gq = GoalQuery(GoalLayout.from_cell_costs(cost, 100))  # metric delays, as Model.plan's on a metric map
    del cost
    gq(0, side * side - 1)
elif who == "ours":
    import numba  # noqa: F401  (llvmlite's LLVM library is mapped here)
    numba_kb = peak_kb()
    from spikenav.swp.grid import GridLayout, GridQuery
    GridQuery(GridLayout.from_cell_costs(np.ones((4, 4), np.int64)))(0, 15)  # runtime loaded, kernels compiled
    base = peak_kb()
    cost = np.random.default_rng(seed).integers(1, 11, size=(side, side), dtype=np.int64)
    gq = GridQuery(GridLayout.from_cell_costs(cost, 1.0))
    del cost
    gq(0, side * side - 1)
else:
    import pyastar2d
    pyastar2d.astar_path(np.ones((4, 4), np.float32), (0, 0), (3, 3), allow_diagonal=True)
    base = peak_kb()
    w = np.random.default_rng(seed).integers(1, 11, size=(side, side), dtype=np.int64).astype(np.float32)
    pyastar2d.astar_path(w, (0, 0), (side - 1, side - 1), allow_diagonal=True)
    numba_kb = numpy_kb
print(json.dumps({"peak_kb": peak_kb(), "base_kb": base, "numpy_kb": numpy_kb, "numba_kb": numba_kb}))
"""


def _child(side: int, seed: int, who: str) -> dict:
    return child_json(_MEM_CHILD, side, seed, who)


def case_grid_memory(ctx, who: str = "ours", name: str = "grid memory") -> dict:
    """Measure a grid map's memory (peak RSS above the loaded runtime) for a corner-to-corner query against pyastar2d.

    Parameters
    ----------
    ctx : Context
        The bench run (its size and seed).
    who : str
        Which engine the measuring subprocess runs for "ours": ``"ours"`` the plain grid wave
        (GridQuery), ``"goal"`` the goal-directed wave on metric delays (GoalQuery).
    name : str
        The case name written into the result.

    Returns
    -------
    dict
        The case's result dict, with the peak sizes in GB.
    """
    side = big_side(ctx)
    target = "map memory (peak RSS above the loaded runtime) <= 2x pyastar2d's"
    ours = _child(side, ctx.seed, who)
    gb = lambda kb: kb / 1024**2  # noqa: E731
    notes = [
        f"{side}x{side} cell costs, corner-to-corner query with path, each side in a fresh subprocess (VmHWM)",
        "ours: GridQuery built from the cell costs (GridLayout.from_cell_costs), no CSR; "
        f"total peak {gb(ours['peak_kb']):.3f} GB, of which {gb(ours['base_kb']):.3f} GB is Python + numpy + "
        "numba/LLVM with the kernels loaded (before the map exists): Python + numpy "
        f"{gb(ours['numpy_kb']):.3f} GB, + import numba {gb(ours['numba_kb'] - ours['numpy_kb']):.3f} GB, + "
        f"LLVM initialised and our kernels loaded {gb(ours['base_kb'] - ours['numba_kb']):.3f} GB",
    ]
    if peer_mod.load("pyastar2d") is None:
        return {**skipped(name, target, "pyastar2d not installed"), "ours_gb": gb(ours["peak_kb"])}
    peer = _child(side, ctx.seed, "astar")
    mine, theirs = ours["peak_kb"] - ours["base_kb"], peer["peak_kb"] - peer["base_kb"]
    notes.append(f"pyastar2d: total peak {gb(peer['peak_kb']):.3f} GB, {gb(peer['base_kb']):.3f} GB before the map")
    numba_kb = ours["numba_kb"] - ours["numpy_kb"]
    notes.append(
        f"total peaks: ours {gb(ours['peak_kb']) / gb(peer['peak_kb']):.2f}x pyastar2d's; numba's runtime is "
        f"a fixed cost independent of the map (import numba alone: {gb(numba_kb):.3f} GB = "
        f"{numba_kb / peer['peak_kb']:.2f}x pyastar2d's whole peak)"
    )
    ratio = mine / max(theirs, 1)
    if who == "goal":
        notes[0] = (
            f"{side}x{side} cell costs 1..10, metric delays, corner-to-corner query with path, each side in "
            "a fresh subprocess (VmHWM)"
        )
        notes[1] = notes[1].replace(
            "GridQuery built from the cell costs (GridLayout.from_cell_costs)",
            "GoalQuery (goal-directed wave) built from the cell costs (GoalLayout.from_cell_costs)",
        )
    return {
        "name": name,
        "ours_s": None,
        "ours_gb": gb(mine),
        "peers": {"pyastar2d": gb(theirs)},
        "ratio": ratio,
        "target": target,
        "met": bool(ratio <= 2.0),
        "repeats": 1,
        "spread": 0.0,
        "notes": notes,
        "unit": "GB",
        "total_peak_gb": gb(ours["peak_kb"]),
        "peer_total_peak_gb": gb(peer["peak_kb"]),
        "ratio_total": ours["peak_kb"] / peer["peak_kb"],
        "numba_import_gb": gb(ours["numba_kb"] - ours["numpy_kb"]),
        "runtime_gb": gb(ours["base_kb"]),
    }
