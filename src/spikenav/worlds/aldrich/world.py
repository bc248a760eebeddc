"""``--world aldrich``: the kinematic park simulator on the Aldrich Park twin.

The same robot, sensors, controller and kernels as the synthetic park
(:class:`~spikenav.worlds.park.world.World`); only the park differs: waypoints, terrain, surfaces,
obstacles and foot traffic come from :class:`~spikenav.worlds.aldrich.twin.TwinSpec`. Each waypoint
cell is its own surface (its fitted rolling resistance), so the simulator's surface table has
one row per waypoint plus the removed cells' roots.
"""

from __future__ import annotations

import math

import numpy as np

from spikenav.worlds.aldrich.twin import BLOCKAGE_RADIUS_M, TwinSpec
from spikenav.worlds.park.config import WorldConfig, WorldConfigError
from spikenav.worlds.park.faults import SensorFaults
from spikenav.worlds.park.terrain import Layout
from spikenav.worlds.park.world import World

#: Raster of the simulator's height and surface maps (metres) and its margin around the park.
RASTER_M, RASTER_MARGIN_M = 0.5, 10.0


def twin_config(spec: TwinSpec, **overrides) -> WorldConfig:
    """The :class:`WorldConfig` of the twin: the robot as in the park, the grid from the data.

    ``root_zones`` are the 46 removed cells (one 1 x 1 zone each), ``road`` the walkway in
    grid coordinates; the terrain and layout fields of the synthetic park are unused.
    """
    g, frame = spec.graph, spec.frame
    if g.origin is None:  # the twin's graph is built from GPS positions, so it has one
        raise WorldConfigError("the twin's waypoint graph has no GPS origin")
    rows, cols = spec.node_at.shape
    walk_rc = frame.to_rc(spec.walkway)
    base = dict(
        rows=int(rows),
        cols=int(cols),
        spacing_m=round(frame.spacing_m, 6),
        origin=tuple(round(float(v), 9) for v in g.origin),
        rotation_deg=round(frame.rotation_deg, 6),
        root_zones=tuple((r, r, c, c) for r, c in spec.removed_cells),
        road=tuple((round(float(a), 6), round(float(b), 6)) for a, b in walk_rc),
        n_pedestrians=int(spec.n_pedestrians),
        tree_rows=(),
        n_extra_trees=0,
        benches=(),
    )
    base.update(overrides)
    return WorldConfig.from_overrides(**base)


def twin_layout(spec: TwinSpec, config: WorldConfig, bare: bool = False, benches: bool = True) -> Layout:
    """Height and surface rasters, trees, benches and walkway of the twin for the kernels
    (``bare``: no trees nor benches; ``benches=False``: trees only).
    """
    xy = spec.graph.xy
    x0, y0 = xy.min(0) - RASTER_MARGIN_M
    x1, y1 = xy.max(0) + RASTER_MARGIN_M
    xs = x0 + RASTER_M * np.arange(int(math.ceil((x1 - x0) / RASTER_M)) + 1)
    ys = y0 + RASTER_M * np.arange(int(math.ceil((y1 - y0) / RASTER_M)) + 1)
    gx, gy = np.meshgrid(xs, ys)
    heights = np.ascontiguousarray(spec.height(gx, gy), dtype=np.float64)
    surface = np.ascontiguousarray(spec.cell_id(gx, gy).astype(np.uint8))
    road = np.ascontiguousarray(spec.walkway, dtype=np.float64)
    if len(road) < 2:
        road = np.ascontiguousarray(np.vstack([xy[0], xy[0] + 1.0]))
    road_cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(road, axis=0), axis=1))])
    trees = np.zeros((0, 3)) if bare else np.ascontiguousarray(spec.trees, dtype=np.float64).reshape(-1, 3)
    bench_circles = (
        np.zeros((0, 3)) if bare or not benches else np.ascontiguousarray(spec.benches, dtype=np.float64).reshape(-1, 3)
    )
    return Layout(heights, surface, np.array([x0, y0, 1.0 / RASTER_M]), trees, bench_circles, road, road_cum)


def cell_name(spec: TwinSpec, x: float, y: float) -> str:
    """``"cell R,C"`` of the twin's waypoint cell under a point, or ``"roots"`` on a removed cell."""
    k = int(spec.cell_id(float(x), float(y)))
    if k >= spec.graph.n_nodes:
        return "roots"
    r, c = spec.graph.rowcol[k]
    return f"cell {r},{c}"


class TwinWorld(World):
    """What a world on the Aldrich Park twin does whatever its engine (the park's or MuJoCo's):
    it calibrates to the twin's band and names the twin's cells.
    """

    spec: TwinSpec

    def calibrate(
        self, n_drives: int = 40, rng: np.random.Generator | None = None, steps: tuple[int, int] = (3, 5)
    ) -> dict:
        """Drive the calibration routes as the park does, then use the twin's band.

        The drives happen (they advance the clock and the generator exactly as in
        :meth:`World.calibrate`), but the band is the twin's (:meth:`TwinSpec.calibration`):
        the one the authors' calibration gave, which their learned map is on. A band refitted
        to random drives through the whole twin would centre every layer on cost 5.5, while the
        authors' costs sit near the bottom of their band (see ``docs/modelling.md``).
        """
        super().calibrate(n_drives=n_drives, rng=rng, steps=steps)
        self._calibration = self.spec.calibration()
        return dict(self._calibration)

    def surface(self, x: float, y: float) -> str:
        """``"cell R,C"`` of the waypoint cell under a point, or ``"roots"`` on a removed cell."""
        return cell_name(self.spec, x, y)


class AldrichWorld(TwinWorld):
    """The park simulator on the Aldrich Park twin (build it with ``make_world("aldrich")``).

    Parameters
    ----------
    spec : TwinSpec
    config : WorldConfig
        From :func:`twin_config` (overrides such as ``n_pedestrians=0`` allowed).
    seed : int
        Seeds the sensor and motion noise (the park itself is fixed by the data).
    name : str
    faults : SensorFaults, optional
    bare : bool
        No trees and benches (used while fitting the terrain and resistance).
    benches : bool
        With the benches (``False``: trees only, for fitting the current of arrivals).

    Notes
    -----
    A waypoint's obstacles are met on the way in: a leg *leaving* a waypoint is driven without
    that waypoint's bench and trees (the robot that got there backs off the bench and leaves
    the way it is facing clear), so a timeout falls on a bench waypoint being driven to, as
    the authors' did, and a tree's obstacle readings go to the waypoint it stands at, as the
    authors' map holds them (docs/modelling.md, "Aldrich twin"). :meth:`truth_raw` drives every
    edge the same way.

    Examples
    --------
    Skipped here: the fit needs the authors' ``fixed_wgts.pkl`` (``spikenav data fetch``) and takes seconds.

    >>> from spikenav.worlds.aldrich import AldrichWorld, load_twin
    >>> from spikenav.worlds.aldrich.world import twin_config
    >>> spec = load_twin()  # doctest: +SKIP
    >>> world = AldrichWorld(spec, twin_config(spec, n_pedestrians=0), seed=0)  # doctest: +SKIP
    >>> world.surface(*world.graph.xy[0])  # doctest: +SKIP
    'cell 0,0'
    """

    def __init__(
        self,
        spec: TwinSpec,
        config: WorldConfig,
        seed: int = 0,
        name: str = "aldrich",
        faults: SensorFaults | None = None,
        bare: bool = False,
        benches: bool = True,
    ):
        if not isinstance(config, WorldConfig):
            raise WorldConfigError(f"config must be a WorldConfig, got {type(config).__name__}")
        # The park's constructor sets up the robot, sensors and state (its grid has the same
        # 17 x 17 cells minus the removed ones); the park itself is then replaced by the twin's.
        super().__init__(config, seed=seed, name=name, faults=faults)
        self.spec = spec
        self.rng = np.random.default_rng(self.seed)  # the twin's layout draws nothing: noise starts here
        self.frame = spec.frame
        self.layout = twin_layout(spec, config, bare=bare, benches=benches)
        self.graph = spec.graph
        b = self.layout.benches
        t = self.layout.trees
        self._tree_node = (
            np.argmin(np.linalg.norm(self.graph.xy[None, :, :] - t[:, None, :2], axis=-1), axis=1)
            if len(t)
            else np.zeros(0, np.int64)
        )
        self._bench_node = (
            np.argmin(np.linalg.norm(self.graph.xy[None, :, :] - b[:, None, :2], axis=-1), axis=1)
            if len(b)
            else np.zeros(0, np.int64)
        )
        self._node_xy = np.ascontiguousarray(self.graph.xy, dtype=np.float64)
        self._surf = spec.surface_table()
        self._truth_cache = {}
        self._calibration = None
        self._rebuild_scenario()
        self.robot_node = -1
        self.reset()

    def _leg_obstacles(
        self, a: int, all_circ: np.ndarray, all_coll: np.ndarray, bench_gone: int = -1
    ) -> tuple[np.ndarray, np.ndarray]:
        """(circles, collision discs) of a leg leaving waypoint ``a``: without ``a``'s trees and
        bench (and without the bench of waypoint ``bench_gone``).
        """
        t, b = self.layout.trees, self.layout.benches
        keep = (self._bench_node != a) & (self._bench_node != bench_gone)
        circ = np.ascontiguousarray(np.vstack([t[self._tree_node != a], all_circ[len(t) :]]), dtype=np.float64)
        coll = np.ascontiguousarray(np.vstack([b[keep], all_coll[len(b) :]]), dtype=np.float64)
        return circ, coll

    def _truth_groups(self):
        """:meth:`truth_raw`'s edges by source waypoint, each driven without the trees and bench of
        the waypoint it leaves, as :meth:`drive` does.
        """
        g = self.graph
        for a in range(g.n_nodes):
            e = np.arange(g.indptr[a], g.indptr[a + 1])
            if len(e):
                yield (e, *self._leg_obstacles(a, self._circ, self._coll))

    def drive(self, nodes):
        """Drive a path (:meth:`World.drive`, leg by leg), each leg without the obstacles it leaves."""
        if not (len(self.layout.benches) or len(self.layout.trees)):
            return super().drive(nodes)
        return self._drive_legs(nodes, lambda k, a, c, circ, coll: self._leg_obstacles(a, circ, coll))

    def drive_recovered(self, nodes, timed_out: bool):
        """Drive a recovered trial with the authors' outcome: every leg but a timed-out last one arrives.

        A leg the authors completed is driven without the destination's bench as well (the robot
        got through). A recovered timeout (``timed_out``: the last leg) is driven with the
        waypoint behind a LiDAR-visible blockage of :data:`BLOCKAGE_RADIUS_M` instead of its
        bench: most of the authors' timed-out legs read high obstacle costs at ordinary currents
        (something in view stopped the robot, it did not push), see ``docs/modelling.md``.
        """
        n = len(nodes)

        def obstacles(k, a, c, circ, coll):
            circ, coll = self._leg_obstacles(a, circ, coll, bench_gone=c)
            if timed_out and k == n - 2:
                block = np.array([[self._node_xy[c, 0], self._node_xy[c, 1], BLOCKAGE_RADIUS_M]])
                circ = np.ascontiguousarray(np.vstack([circ, block]))
            return circ, coll

        return self._drive_legs(nodes, obstacles)

    def _drive_legs(self, nodes, obstacles):
        """Drive ``nodes`` leg by leg; ``obstacles(k, a, c, circles, discs)`` gives leg k's (a -> c) obstacles."""
        nodes = [self._check_node(v) for v in nodes]
        if len(nodes) < 2:
            return super().drive(nodes)
        for a, c in zip(nodes[:-1], nodes[1:]):  # the whole path is checked before any leg is driven
            if c not in self.graph.indices[self.graph.indptr[a] : self.graph.indptr[a + 1]]:
                return super().drive(nodes)  # World.drive refuses it with its own message
        all_coll = self._coll  # the benches, then the hidden obstacles an experiment placed
        all_circ = self._circ  # the trees, then the visible obstacles an experiment placed
        res = None
        try:
            for k, (a, c) in enumerate(zip(nodes[:-1], nodes[1:])):
                self._circ, self._coll = obstacles(k, a, c, all_circ, all_coll)
                leg = super().drive([a, c])
                if res is None:
                    res = leg
                else:
                    res.visits.extend(leg.visits)
                    res.seconds += leg.seconds
                    res.timed_out, res.timeout_node, res.end_node = leg.timed_out, leg.timeout_node, leg.end_node
                if leg.timed_out:
                    break
        finally:
            self._coll, self._circ = all_coll, all_circ
        return res
