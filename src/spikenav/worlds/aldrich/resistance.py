"""Fitting the Aldrich Park twin's rolling resistance: the cells under the legs, one Gauss-Newton step.

Building blocks of :func:`spikenav.worlds.aldrich.build.build_twin` (the frame and terrain:
:mod:`spikenav.worlds.aldrich.fit`):

* :func:`cell_of` and :func:`leg_cell_fractions` - the waypoint cell (nearest grid cell) under
  a point, and the share of each leg spent in each cell;
* :func:`fit_resistance_step` - one damped Gauss-Newton step (:func:`scipy.sparse.linalg.lsqr`)
  of the per-cell rolling resistance toward a per-edge current target, smoothed over the
  waypoint graph.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from spikenav.worlds.aldrich.fit import AffineFrame, in_mean_operator, leg_samples


def cell_of(frame: AffineFrame, node_at: np.ndarray, xy: np.ndarray, outside: int) -> np.ndarray:
    """Waypoint id of the grid cell (nearest grid point) under each point; ``outside`` where
    that cell is a removed one. Points beyond the grid take the nearest border cell.
    """
    rc = np.rint(frame.to_rc(np.asarray(xy, float))).astype(np.int64)
    rows, cols = node_at.shape
    r = np.clip(rc[..., 0], 0, rows - 1)
    c = np.clip(rc[..., 1], 0, cols - 1)
    ids = node_at[r, c]
    return np.where(ids >= 0, ids, outside)


def leg_cell_fractions(
    frame: AffineFrame, node_at: np.ndarray, xy_src: np.ndarray, xy_dst: np.ndarray, n_cells: int, reach_m: float
) -> sp.csr_matrix:
    """(E, n_cells + 1) share of each leg's samples in each cell (last column: removed cells)."""
    samples = leg_samples(xy_src, xy_dst, reach_m, k=32)
    E, k, _ = samples.shape
    ids = cell_of(frame, node_at, samples.reshape(-1, 2), n_cells)
    rows = np.repeat(np.arange(E), k)
    return sp.csr_matrix((np.full(E * k, 1.0 / k), (rows, ids)), shape=(E, n_cells + 1))


def fit_resistance_step(
    W: sp.csr_matrix,
    simulated: np.ndarray,
    target: np.ndarray,
    use: np.ndarray,
    crr: np.ndarray,
    gain_A: float,
    src: np.ndarray,
    dst: np.ndarray,
    smooth: float = 0.05,
    bounds: tuple[float, float] = (0.01, 0.6),
    per_edge: bool = False,
) -> np.ndarray:
    """One Gauss-Newton step of the per-cell rolling resistance toward the node-level current.

    The mean current of a leg is modelled as ``simulated + gain_A * W @ (crr_new - crr)``
    (``gain_A`` = amperes per unit rolling coefficient: weight / 2 / force-per-ampere). The
    equations are the means over the used legs *into* each waypoint (what a learner that
    updates every delay into the waypoint it entered can represent), solved by LSQR together
    with ``smooth`` times the graph Laplacian of ``crr_new`` (which alone sets the cells no
    used leg reaches). Returns the new coefficients, clipped to ``bounds``; the last entry
    (the removed cells' surface) is kept. With ``per_edge`` every used leg is an equation of its
    own (for targets that are measured leg costs, which a learner of driven edges can hold).
    """
    from scipy.sparse.linalg import lsqr

    n = len(crr) - 1
    e = np.where(use)[0]
    M = sp.csr_matrix((np.ones(len(e)), (np.arange(len(e)), e)), shape=(len(e), len(dst))) if per_edge else None
    M = in_mean_operator(dst, use, n) if M is None else M
    keep = np.asarray(M.sum(1)).ravel() > 0
    Wu = (M @ W[:, :n])[keep] * gain_A
    resid = (M @ (np.asarray(target, float) - np.asarray(simulated, float)))[keep]
    A_adj = sp.coo_matrix((np.ones(len(src)), (src, dst)), shape=(n, n)).tocsr()
    A_adj = ((A_adj + A_adj.T) > 0).astype(float)
    Lap = (sp.diags(np.asarray(A_adj.sum(1)).ravel()) - A_adj).tocsr()
    A = sp.vstack([Wu, smooth * Lap]).tocsr()
    b = np.concatenate([resid, -smooth * (Lap @ crr[:n])])
    delta = lsqr(A, b, damp=1e-3, atol=1e-12, btol=1e-12, iter_lim=20000)[0]
    out = crr.copy()
    out[:n] = np.clip(crr[:n] + delta, *bounds)
    return out
