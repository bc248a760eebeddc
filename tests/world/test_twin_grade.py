"""The twin's grade: the potential read from an asymmetric current, and a terrain fitted to it.

The references are built here from a known plane: its heights give every leg's grade and its
|pitch| + |roll| exactly (a plane's pitch and roll are the same at every point of a leg), so
the fits are checked against the terrain that produced their inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spikenav import WaypointGraph
from spikenav.worlds.aldrich.fit import MARGIN, AffineFrame
from spikenav.worlds.aldrich.grade import current_band, edge_grades, grade_potential
from spikenav.worlds.aldrich.terrain_fit import fit_terrain

ROWS = COLS = 9
#: The plane rises this many radians along +row (south), and a little along +col.
RISE_ROW, RISE_COL = math.radians(3.0), math.radians(1.0)


def _plane():
    g = WaypointGraph.grid(ROWS, COLS, 5.0)
    frame = AffineFrame.fit(g.rowcol, g.xy)
    rc = g.rowcol.astype(float)
    heights = 5.0 * (rc[:, 0] * math.tan(RISE_ROW) + rc[:, 1] * math.tan(RISE_COL))
    return g, frame, heights


def test_potential_recovers_the_uphill_direction_from_noisy_leg_costs():
    g, _, heights = _plane()
    rng = np.random.default_rng(4)
    cost = 3.0 + 2.0 * (heights[g.edge_dst] - heights[g.edge_src]) + rng.normal(0, 0.3, g.n_edges)
    use = rng.random(g.n_edges) < 0.6  # one leg in 0.6 driven, often in one direction only
    a, pot = grade_potential(g.edge_src, g.edge_dst, cost, use, g.n_nodes)
    assert abs(a - 3.0) < 0.1
    assert np.corrcoef(pot, heights)[0, 1] > 0.99
    grades = edge_grades(pot, g.edge_src, g.edge_dst)
    true = 2.0 * (heights[g.edge_dst] - heights[g.edge_src])
    assert np.corrcoef(grades, true)[0, 1] > 0.9 and np.allclose(grades.mean(), 0.0, atol=1e-9)


def test_terrain_with_grade_takes_the_sign_the_magnitudes_leave_open():
    g, frame, heights = _plane()
    xy_s, xy_d = g.xy[g.edge_src], g.xy[g.edge_dst]
    d = xy_d - xy_s
    head = d / np.linalg.norm(d, axis=1, keepdims=True)
    # the plane's gradient in metres per metre, east/north: heights = A_inv-mapped rise per cell
    rc_grad = np.array([math.tan(RISE_ROW), math.tan(RISE_COL)]) * 5.0  # per grid step
    grad_xy = frame.Linv.T @ rc_grad
    pitch = head @ grad_xy
    roll = -head[:, 1] * grad_xy[0] + head[:, 0] * grad_xy[1]
    noise = 0.01
    eps2 = (2 / math.pi) * noise**2
    target = np.sqrt(pitch**2 + eps2) + np.sqrt(roll**2 + eps2)
    use = np.ones(g.n_edges, bool)
    grade = 10.0 * pitch  # cost units of current: 10 per radian of pitch
    z, info = fit_terrain(frame, (ROWS, COLS), xy_s, xy_d, target, use, noise, reach_m=0.0, grade=grade)
    fitted = z[MARGIN : MARGIN + ROWS, MARGIN : MARGIN + COLS][g.rowcol[:, 0], g.rowcol[:, 1]]
    assert np.corrcoef(fitted, heights)[0, 1] > 0.99  # uphill where the plane rises, not mirrored
    assert info["grade_scale"] == pytest.approx(0.1, rel=0.1) and info["grade_r"] > 0.99
    assert info["r"] > 0.9


def test_current_band_follows_the_scale_and_refuses_a_bad_one():
    lo, hi = current_band(0.9, 0.03, 6.95)
    assert lo == 0.9 and hi == pytest.approx(0.9 + 9 * 6.95 * 0.03)
    assert current_band(0.9, 0.06, 6.95)[1] - 0.9 == pytest.approx(2 * (hi - 0.9))
    for bad in (0.0, -0.01, float("nan")):
        with pytest.raises(ValueError, match="grade scale must be positive"):
            current_band(0.9, bad, 6.95)
