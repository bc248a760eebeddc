"""The Aldrich Park twin: a park rebuilt from the authors' learned network (``fixed_wgts.pkl``).

:func:`~spikenav.worlds.aldrich.build.load_twin` returns a :class:`TwinSpec`, a plain data object that any world can consume
(the kinematic :class:`~spikenav.worlds.aldrich.world.AldrichWorld` here, a physics world
elsewhere). Everything in it is in the twin's local east/north frame (metres, ENU on WGS84 at
the mean GPS position of the waypoints, as :func:`spikenav.import_legacy` builds it) and is
fully determined by the network file (no randomness, no seed):

``graph``
    The 243 waypoints at their GPS positions and the released 1720 directed edges
    (:class:`~spikenav.core.graph.WaypointGraph`; node and edge ids as in ``import_legacy``).
``removed_cells``
    The 46 ``(row, col)`` grid cells the authors removed (no waypoint there).
``frame``
    :class:`~spikenav.worlds.aldrich.fit.AffineFrame`, grid ``(row, col)`` <-> metres.
``real``, ``driven``
    The authors' learned layers per edge (``current``, ``obstacle``, ``slope``, ``blocked``)
    and the edges the robot drove (a value that left the initial delay 1, see
    :func:`~spikenav.worlds.aldrich.fit.driven_edges`).
``target``
    Per-edge target costs: the real value on driven edges; elsewhere the harmonic fill of the
    node means over the waypoint graph (see ``docs/modelling.md``, "Aldrich twin").
``height``
    :class:`~spikenav.worlds.aldrich.fit.Heightfield`, ``height(x, y)`` in metres; its
    ``heights`` array holds the fitted node heights on the grid plus a 2-cell margin.
``cell_crr``
    Rolling-resistance coefficient per waypoint cell (``cell_crr[i]`` for node ``i``; the
    extra last entry is the removed cells' root surface). ``cell_id(x, y)`` gives the cell
    under a point (nearest grid cell).
``trees``, ``benches``
    ``(n, 3)`` circles ``(x, y, radius)``: trees are seen by the LiDAR and block; benches
    block but sit below the scan plane.
``walkway``, ``n_pedestrians``
    ``(q, 2)`` polyline (metres) the foot traffic walks along, and how many people.
``bands``
    The calibration band per measured layer, the readings of cost 1 and cost 10:
    ``{"current": (A, A), "slope": (rad, rad), "obstacle": (0, fraction)}``. An edge of
    target cost ``v`` is built to read ``lo + (v - 1) / 9 * (hi - lo)``; ``calibration()``
    gives the band as :class:`~spikenav.core.layers.Calibration` (mean -/+ 2 sd).
``fit``
    How well the simulator reproduces the targets after fitting (Pearson r, rmse).

Where the data is: :func:`spikenav.formats.authors.data.aldrich_dir` (``../shared/data/aldrich`` or the
fetched-data cache); without it :class:`TwinDataError` says how to fetch it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spikenav.core.graph import WaypointGraph
from spikenav.worlds.aldrich import fit as twin_fit
from spikenav.worlds.aldrich import resistance as twin_resistance
from spikenav.worlds.park.config import WorldError

#: The layers of the authors' map the twin reproduces (legacy indices 0, 1, 4, 5).
TWIN_LAYERS = ("current", "obstacle", "slope", "blocked")
#: The calibration band of the twin (the readings that map to costs 1 and 10): current (A)
#: and slope (rad, mean |pitch| + |roll|). An edge of target cost ``v`` reads
#: ``lo + (v - 1) / 9 * (hi - lo)`` (see ``docs/modelling.md``, "Aldrich twin").
CURRENT_BAND = (0.9, 6.3)
SLOPE_BAND = (math.radians(1.0), math.radians(10.0))
#: Surface roughness (vibration sd, rad), current noise (A) and speed factor of every cell:
#: one surface everywhere, as the paper found similar current on grass, dirt and pavement.
CELL_ROUGH, CELL_INOISE, CELL_SPEEDF = 0.008, 0.07, 0.99
#: The removed cells' surface (root structures), as in the synthetic park.
ROOTS = (0.30, 0.060, 0.20, 0.05)
#: Trees per unit of obstacle cost above 1 at a waypoint (at most MAX_TREES), and where.
TREES_PER_COST, MAX_TREES, TREE_RING_M, TREE_RADIUS_M = 1.5, 3, 1.8, 0.25
#: A bench on each waypoint whose blocked cost is at least this, of this radius: the robot
#: stalls 1.25 m from the waypoint (bench plus robot radius), beyond the 0.9 m reach, so it
#: arrives only when its GPS estimate errs toward the waypoint (after pushing, at a high
#: current); a leg leaving the waypoint is driven without its bench (AldrichWorld.drive).
BENCH_BLOCKED, BENCH_RADIUS_M = 1.5, 1.0
#: A recovered timeout replayed (AldrichWorld.drive_recovered): the waypoint behind a
#: LiDAR-visible blockage of this radius, beyond the 0.9 m reach with the robot's radius.
BLOCKAGE_RADIUS_M = 1.5
#: Foot traffic: people on the walkway through the most obstacle-laden waypoints.
N_PEDESTRIANS = 2
#: Fitting: Laplacian weight of the terrain, simulator correction rounds, resistance rounds.
TERRAIN_SMOOTH, TERRAIN_ROUNDS, RESISTANCE_ROUNDS, RESISTANCE_SMOOTH = 0.05, 1, 2, 0.05
#: Fit the terrain to the node means of the slope layer (True) or to every edge (False).
TERRAIN_NODE_MEANS = True


class TwinDataError(WorldError):
    """The twin was asked for without the authors' network (or the network is unusable)."""


@dataclass
class TwinSpec:
    """The Aldrich Park twin as data (see the module docstring for every field).

    Examples
    --------
    Skipped here: the fit needs the authors' ``fixed_wgts.pkl`` (``spikenav data fetch``) and takes seconds.

    >>> from spikenav.worlds.aldrich import load_twin
    >>> spec = load_twin()  # doctest: +SKIP
    >>> sorted(spec.bands)  # doctest: +SKIP
    ['current', 'obstacle', 'slope']
    """

    network: str
    sha256: str
    graph: WaypointGraph
    removed_cells: tuple
    frame: twin_fit.AffineFrame
    real: dict
    driven: np.ndarray
    target: dict
    height: twin_fit.Heightfield
    cell_crr: np.ndarray
    node_at: np.ndarray
    trees: np.ndarray
    benches: np.ndarray
    walkway: np.ndarray
    n_pedestrians: int
    bands: dict
    fit: dict = field(default_factory=dict)

    def cell_id(self, x, y) -> np.ndarray:
        """Waypoint cell under east/north points (``len(graph)`` on a removed cell)."""
        xy = np.stack(np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float)), axis=-1)
        return twin_resistance.cell_of(self.frame, self.node_at, xy, self.graph.n_nodes)

    def surface_table(self) -> np.ndarray:
        """(n_nodes + 1, 4) rows ``(crr, roughness, current noise, speed factor)`` per cell."""
        n = self.graph.n_nodes
        tab = np.empty((n + 1, 4))
        tab[:n] = (0.0, CELL_ROUGH, CELL_INOISE, CELL_SPEEDF)
        tab[:n, 0] = self.cell_crr[:n]
        tab[n] = ROOTS
        return np.ascontiguousarray(tab)

    def calibration(self) -> dict:
        """The twin's calibration: ``{"current", "obstacle", "slope"}`` -> Calibration whose
        mean -/+ 2 sd are the band ends (costs 1 and 10).
        """
        from spikenav.core.layers import Calibration

        return {k: Calibration(mean=(lo + hi) / 2.0, sd=(hi - lo) / 4.0) for k, (lo, hi) in self.bands.items()}

    def summary(self) -> dict:
        """JSON-friendly counts and fit figures."""
        return {
            "network": self.network,
            "sha256": self.sha256,
            "waypoints": int(self.graph.n_nodes),
            "edges": int(self.graph.n_edges),
            "removed_cells": len(self.removed_cells),
            "driven_edges": int(self.driven.sum()),
            "trees": int(len(self.trees)),
            "benches": int(len(self.benches)),
            "pedestrians": int(self.n_pedestrians),
            "fit": dict(self.fit),
        }


def network_path(path: str | Path | None = None) -> Path:
    """The authors' ``fixed_wgts.pkl``: ``path`` or the one :func:`spikenav.formats.authors.data.aldrich_dir` finds.

    Raises
    ------
    TwinDataError
        No network file (with how to fetch it).
    """
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise TwinDataError(f"the Aldrich twin network {p} does not exist")
        return p
    from spikenav.formats.authors.data import aldrich_dir

    d = aldrich_dir()
    if d is None or not (Path(d) / "fixed_wgts.pkl").is_file():
        raise TwinDataError(
            "the Aldrich Park twin needs the authors' network fixed_wgts.pkl: "
            "run `spikenav data fetch` (or put the shared data beside the checkout)"
        )
    return Path(d) / "fixed_wgts.pkl"


def band_reading(cost: np.ndarray, band: tuple[float, float]) -> np.ndarray:
    """The raw reading that the calibration ``band`` (readings of costs 1 and 10) maps to ``cost``."""
    lo, hi = band
    return lo + (np.asarray(cost, float) - 1.0) / 9.0 * (hi - lo)
