"""Calibration drives and the world's expected cost per edge (the truth learned maps are scored on)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from spikenav.core.layers import COST_MAX, COST_MIN, Calibration
from spikenav.robot.calibration_drives import add_band_readings, calibration_route
from spikenav.worlds.park.config import WorldError
from spikenav.worlds.park.host import ParkHost, TruthGroup
from spikenav.worlds.park.leg import truth_kernel


def fit_calibration(current, obstacle, slope) -> dict[str, Calibration]:
    """Sensor -> cost calibrations from per-leg readings (the paper's mean +/- 2 sd band).

    The obstacle fraction is mostly 0, where mean - 2 sd would map "no obstacle" to a mid cost;
    its band is [0, mean + 2 sd] instead (upper end at least 0.05).

    Parameters
    ----------
    current, obstacle, slope : sequences of per-leg readings (at least two each)

    Returns
    -------
    dict
        ``{"current", "obstacle", "slope"}`` -> :class:`~spikenav.core.layers.Calibration`.
    """
    o = np.asarray(obstacle, dtype=np.float64)
    high = max(float(o.mean() + 2.0 * o.std(ddof=1)), 0.05)
    return {
        "current": Calibration.fit(current),
        "obstacle": Calibration(mean=high / 2.0, sd=high / 4.0),
        "slope": Calibration.fit(slope),
    }


class CalibrationMixin:
    """:meth:`calibrate`, :meth:`truth_raw` and :meth:`truth` of :class:`~spikenav.worlds.World`."""

    _calibration: dict[str, Calibration] | None

    def calibrate(
        self: ParkHost, n_drives: int = 40, rng: np.random.Generator | None = None, steps: tuple[int, int] = (3, 5)
    ) -> dict[str, Calibration]:
        """Drive random short routes and fit the sensor -> cost calibrations (mean +/- 2 sd).

        Parameters
        ----------
        n_drives : int
            Number of random routes. Before each, the robot is carried (no time, no
            measures) to a random waypoint, so the readings cover the whole park.
        rng : numpy.random.Generator, optional
            Chooses the routes (default: the world's generator). Sensor noise always comes
            from the world's generator.
        steps : (int, int)
            Inclusive range of the number of waypoints per route.

        Returns
        -------
        dict
            ``{"current", "obstacle", "slope"}`` -> :class:`~spikenav.core.layers.Calibration`.

        Notes
        -----
        Current and slope use the paper's band, mean +/- 2 sd of the per-waypoint readings.
        The obstacle fraction is mostly 0, where mean - 2 sd would be negative and map "no
        obstacle" to a mid cost; its band is [0, mean + 2 sd] instead (upper end at least 0.05
        so the sd is never 0), i.e. no obstacle in view is always the minimum cost.

        The drives are real drives: they advance :attr:`sim_time_s`, draw from the world's
        generator and leave the robot where the last route ended (read :attr:`robot_node`,
        or call :meth:`reset`, afterwards). The result is kept as the default for :meth:`truth`.
        """
        if int(n_drives) < 1:
            raise WorldError(f"calibration needs at least one drive, got {n_drives}")
        route_rng = self.rng if rng is None else rng
        lo, hi = int(steps[0]), int(steps[1])
        if not 1 <= lo <= hi:
            raise WorldError(f"steps must be 1 <= lo <= hi, got {steps!r}")
        cur: list[float] = []
        obs: list[float] = []
        slo: list[float] = []
        for _ in range(int(n_drives)):
            # Start each route on a random waypoint so the band covers the whole park.
            self._teleport(int(route_rng.integers(self.graph.n_nodes)), add_time=False)
            route = calibration_route(self.graph, self.robot_node, (lo, hi), route_rng)
            add_band_readings(self.drive(route).visits, cur, obs, slo)
        if len(cur) < 2:
            raise WorldError("calibration collected fewer than two readings; use more drives")
        cal = fit_calibration(cur, obs, slo)
        self._calibration = cal
        return cal

    def truth_raw(self: ParkHost) -> dict[str, np.ndarray]:
        """Per-edge expected raw measures by the world's own model (cached per scenario).

        Every directed edge is driven ``truth_repeats`` times from its source waypoint, heading
        already aligned (the turn at the start depends on the path, not on the edge), with
        fresh GPS errors and pedestrians, from a generator derived from the world's seed, so
        the world's own generator is untouched and the truth is the same for every run.

        Returns
        -------
        dict
            ``current`` (A), ``obstacle`` (fraction), ``slope`` (rad), ``timeout`` (rate), each
            of shape ``(n_edges,)``.
        """
        key = self._scenario_version
        if key not in self._truth_cache:
            g = self.graph
            src, dst = g.edge_src, g.edge_dst
            closed = np.array([(int(a), int(b)) in self._closed_edges for a, b in zip(src, dst)], dtype=np.bool_)
            reps = int(self.config.truth_repeats)
            result = np.zeros((g.n_edges, reps, 4))
            lo, hi = self.config.pedestrian_speed_mps
            trng = np.random.default_rng([self.seed, 0x7275])
            for e, circ, coll in self._truth_groups():
                part = np.zeros((len(g.edge_src[e]), reps, 4))
                truth_kernel(
                    np.ascontiguousarray(self._node_xy[src[e]]),
                    np.ascontiguousarray(self._node_xy[dst[e]]),
                    np.ascontiguousarray(closed[e]),
                    np.ascontiguousarray(g.edge_length_m[e], dtype=np.float64),
                    reps,
                    self._P,
                    self._RP,
                    self.layout.heights,
                    self.layout.tg,
                    self.layout.surface,
                    self._surf,
                    circ,
                    coll,
                    self.layout.road,
                    self.layout.road_cum,
                    self._closed_xy,
                    int(self.config.n_pedestrians),
                    float(lo),
                    float(hi),
                    self._ped_lateral(),
                    trng,
                    part,
                )
                result[e] = part
            m = result.mean(axis=1)
            raw = {"current": m[:, 0], "obstacle": m[:, 1], "slope": m[:, 2], "timeout": m[:, 3]}
            for v in raw.values():
                v.setflags(write=False)
            self._truth_cache = {key: raw}
        return self._truth_cache[key]

    def _truth_groups(self: ParkHost) -> Iterable[TruthGroup]:
        """(edges, circles, collision discs) to drive :meth:`truth_raw`'s edges with, in order:
        here every edge among every obstacle (a world whose legs meet other obstacles overrides it).
        """
        return [(slice(None), self._circ, self._coll)]

    def truth(self: ParkHost, calibration: dict[str, Calibration] | None = None) -> dict[str, np.ndarray]:
        """Per-edge expected cost per layer in [1, 10], for scoring learned maps.

        Parameters
        ----------
        calibration : dict, optional
            As returned by :meth:`calibrate` (default: the last calibration of this world).

        Returns
        -------
        dict
            ``current``, ``obstacle``, ``slope``: the calibrated expected measures;
            ``blocked``: ``1 + 9 * timeout rate`` (10 for an edge that always times out).
        """
        if calibration is None:
            calibration = self._calibration
        if calibration is None:
            raise WorldError("truth needs a calibration: call world.calibrate() first or pass one")
        raw = self.truth_raw()
        out = {
            name: np.asarray(calibration[name].to_cost(raw[name]), dtype=np.float64)
            for name in ("current", "obstacle", "slope")
        }
        out["blocked"] = COST_MIN + (COST_MAX - COST_MIN) * raw["timeout"]
        return out


#: The released robot code's per-leg bands (``rob_jackal.py``, commit 410f13f): a leg's mean
#: reading maps linearly onto [1, 10] between them and is clipped. Current in A
#: (``CURRMIN``/``CURRMAX``), slope as the mean of |roll| + |pitch| in rad (``SLOPEMIN``/``SLOPEMAX``),
#: obstacle as the blocked fraction of the leg.
RELEASE_BANDS = {"current": (0.6, 10.0), "obstacle": (0.0, 1.0), "slope": (0.0, 0.5)}


def band_calibration(low: float, high: float) -> Calibration:
    """The :class:`~spikenav.core.layers.Calibration` mapping ``[low, high]`` linearly onto [1, 10] (clipped)."""
    if not (np.isfinite(low) and np.isfinite(high) and high > low):
        raise WorldError(f"a cost band needs finite low < high, got ({low!r}, {high!r})")
    return Calibration(mean=(low + high) / 2.0, sd=(high - low) / 4.0, n_sd=2.0)


def release_calibration(bands: dict | None = None) -> dict[str, Calibration]:
    """The release's bands (:data:`RELEASE_BANDS`, or ``bands`` overriding some) as calibrations."""
    use = {**RELEASE_BANDS, **(bands or {})}
    return {k: band_calibration(*use[k]) for k in ("current", "obstacle", "slope")}
