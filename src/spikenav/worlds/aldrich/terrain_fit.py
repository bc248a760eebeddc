"""Fitting the Aldrich Park twin's terrain: node heights whose legs read the slope layer.

:func:`fit_terrain` fits node heights on the (margin-padded) grid, bilinear in grid
coordinates (:class:`~spikenav.worlds.aldrich.fit.Heightfield`), by sparse nonlinear least
squares (:func:`levenberg_marquardt`) so that the mean ``|pitch| + |roll|`` along each driven
edge matches a target, with a Laplacian smoothness term that alone shapes the terrain where the
robot never drove; optionally the legs' signed pitch follows a grade too
(:mod:`spikenav.worlds.aldrich.grade`), which fixes the sign the magnitudes leave open.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import lsqr

from spikenav.worlds.aldrich.fit import MARGIN, AffineFrame, in_mean_operator, leg_samples

__all__ = ["fit_terrain", "levenberg_marquardt"]


def _slope_operators(frame: AffineFrame, shape: tuple[int, int], samples: np.ndarray, headings: np.ndarray):
    """Sparse (E*k, n_h) matrices giving pitch and roll (rad, small-angle) at every sample."""
    ny, nx = shape
    E, k, _ = samples.shape
    u = frame.to_rc(samples.reshape(-1, 2)) + MARGIN
    r = np.clip(u[:, 0], 0.0, ny - 1.0 - 1e-9)
    c = np.clip(u[:, 1], 0.0, nx - 1.0 - 1e-9)
    i = np.floor(r).astype(np.int64)
    j = np.floor(c).astype(np.int64)
    tr, tc = r - i, c - j
    idx = lambda a, b: a * nx + b  # noqa: E731
    n00, n01, n10, n11 = idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1)
    # d h / d row and d h / d col as weights on the four corners
    dr = np.stack([-(1 - tc), -tc, (1 - tc), tc], 1)
    dc = np.stack([-(1 - tr), (1 - tr), -tr, tr], 1)
    cols = np.stack([n00, n01, n10, n11], 1)
    # chain rule: grad_xy = Linv^T grad_rc
    Li = frame.Linv  # rows (r, c), columns (x, y)
    gx = dr * Li[0, 0] + dc * Li[1, 0]
    gy = dr * Li[0, 1] + dc * Li[1, 1]
    hx = np.repeat(headings[:, 0], k)[:, None]
    hy = np.repeat(headings[:, 1], k)[:, None]
    pitch_w = gx * hx + gy * hy
    roll_w = -gx * hy + gy * hx
    rows = np.repeat(np.arange(E * k), 4)
    n_h = ny * nx
    P = sp.csr_matrix((pitch_w.ravel(), (rows, cols.ravel())), shape=(E * k, n_h))
    R = sp.csr_matrix((roll_w.ravel(), (rows, cols.ravel())), shape=(E * k, n_h))
    return P, R


def levenberg_marquardt(fun, jac, x0: np.ndarray, max_iter: int = 60, tol: float = 1e-9):
    """Minimise ``0.5 * |fun(x)|**2`` by Levenberg-Marquardt with a sparse Jacobian.

    Each step solves ``(J^T J + mu diag(J^T J)) dx = -J^T f`` with a sparse direct solver
    (:func:`scipy.sparse.linalg.spsolve`); ``mu`` shrinks after a step that lowers the cost
    and grows after one that does not. Returns ``(x, cost, evaluations)``.
    """
    from scipy.sparse.linalg import spsolve

    x = np.asarray(x0, float).copy()
    f = fun(x)
    cost = 0.5 * float(f @ f)
    mu, nfev = 1e-3, 1
    for _ in range(int(max_iter)):
        J = jac(x)
        JtJ = (J.T @ J).tocsc()
        g = J.T @ f
        d = JtJ.diagonal()
        step_ok = False
        for _ in range(12):
            A = JtJ + sp.diags(mu * np.maximum(d, 1e-12)).tocsc()
            dx = -spsolve(A, g)
            f_new = fun(x + dx)
            nfev += 1
            c_new = 0.5 * float(f_new @ f_new)
            if c_new < cost:
                step_ok = True
                break
            mu *= 10.0
        if not step_ok:
            break
        x, f = x + dx, f_new
        done = cost - c_new <= tol * max(cost, 1e-300)
        cost = c_new
        mu = max(mu / 3.0, 1e-9)
        if done:
            break
    return x, cost, nfev


def _laplacian_grid(ny: int, nx: int) -> sp.csr_matrix:
    """5-point Laplacian (free boundary) of an ny x nx grid, as a sparse operator."""

    def lap1(n):
        D = sp.diags([np.ones(n - 1), -np.ones(n - 1)], [0, 1], shape=(n - 1, n))
        return D.T @ D

    return (sp.kron(lap1(ny), sp.identity(nx)) + sp.kron(sp.identity(ny), lap1(nx))).tocsr()


def _target_operator(dst: np.ndarray | None, use: np.ndarray) -> sp.csr_matrix:
    """What the fit matches: each used leg (``dst`` None), or the mean over the used legs into each node."""
    E = int(use.sum())
    if dst is None:
        return sp.identity(E, format="csr")
    M = in_mean_operator(np.asarray(dst), use, int(np.max(dst)) + 1)[:, np.where(use)[0]]
    return M[np.asarray(M.sum(1)).ravel() > 0].tocsr()


def _random_start(ny: int, nx: int, amp: float, seed: int) -> np.ndarray:
    """A smooth random (ny, nx) terrain of amplitude ``amp``: four plane waves 5-9 cells long."""
    rng = np.random.default_rng(seed)
    rr, cc = np.meshgrid(np.arange(ny, dtype=float), np.arange(nx, dtype=float), indexing="ij")
    z0 = np.zeros((ny, nx))
    for _ in range(4):
        ang = rng.uniform(0, 2 * math.pi)
        lam = rng.uniform(5.0, 9.0)
        z0 += amp * np.sin(2 * math.pi * (rr * math.cos(ang) + cc * math.sin(ang)) / lam + rng.uniform(0, 2 * math.pi))
    return z0


class _TiltProblem:
    """The least-squares problem of :func:`fit_terrain`: residuals and their sparse Jacobian.

    Rows: the (node-mean) tilt readings against the target, with a grade each leg's mean pitch
    against ``scale * grade`` (the scale is the last unknown), the smoothness, the ridge.
    """

    def __init__(self, P, R, avg, G, tgt, eps2, grade, smooth_op, ridge):
        self.P, self.R, self.avg, self.G, self.tgt, self.eps2 = P, R, avg, G, tgt, eps2
        self.gr, self.S, self.ridge = grade, smooth_op, ridge
        self.AP = (avg @ P).tocsr()
        self.n_h = P.shape[1]

    def model(self, z):
        """Mean modelled ``|pitch| + |roll|`` per leg, and the derivatives of the two terms."""
        p = self.P @ z
        q = self.R @ z
        sp_, sq = np.sqrt(p * p + self.eps2), np.sqrt(q * q + self.eps2)
        return self.avg @ (sp_ + sq), p / sp_, q / sq

    def fun(self, x):
        z = x[: self.n_h]
        m, _, _ = self.model(z)
        parts = [self.G @ (m - self.tgt)] + ([self.AP @ z - x[self.n_h] * self.gr] if self.gr is not None else [])
        return np.concatenate(parts + [self.S @ z, self.ridge * z])

    def jac(self, x):
        _, dp, dq = self.model(x[: self.n_h])
        J = self.G @ (self.avg @ (sp.diags(dp) @ self.P + sp.diags(dq) @ self.R))
        ridge = self.ridge * sp.identity(self.n_h)
        if self.gr is None:
            return sp.vstack([J, self.S, ridge]).tocsr()
        pad = lambda M: sp.hstack([M, sp.csr_matrix((M.shape[0], 1))])  # noqa: E731
        grade_rows = sp.hstack([self.AP, sp.csr_matrix(-self.gr[:, None])])
        return sp.vstack([pad(J), grade_rows, pad(self.S), pad(ridge)]).tocsr()


def _grade_start(AP: sp.csr_matrix, grade: np.ndarray, mean_tilt: float, smooth_op, ridge: float):
    """Heights whose legs' mean pitch is ``scale * grade`` (least squares, smoothed), and that scale:
    the grade's terrain, its pitch about a quarter of the mean tilt (``|pitch| + |roll|``).
    """
    n_h = AP.shape[1]
    s0 = 0.25 * mean_tilt / max(float(np.mean(np.abs(grade))), 1e-9)
    A0 = sp.vstack([AP, smooth_op, ridge * sp.identity(n_h)]).tocsr()
    b = np.concatenate([s0 * grade, np.zeros(smooth_op.shape[0] + n_h)])
    return lsqr(A0, b, atol=1e-12, btol=1e-12, iter_lim=20000)[0], s0


def fit_terrain(
    frame: AffineFrame,
    grid_shape: tuple[int, int],
    xy_src: np.ndarray,
    xy_dst: np.ndarray,
    target_rad: np.ndarray,
    use: np.ndarray,
    noise_rad: float,
    reach_m: float,
    smooth: float = 0.05,
    init: np.ndarray | None = None,
    seed: int = 2024,
    dst: np.ndarray | None = None,
    grade: np.ndarray | None = None,
    grade_scale: float | None = None,
) -> tuple[np.ndarray, dict]:
    """Node heights whose mean ``|pitch| + |roll|`` along each used leg matches ``target_rad``.

    Parameters
    ----------
    frame : AffineFrame
    grid_shape : (rows, cols) of the waypoint grid (the height grid adds :data:`MARGIN`).
    xy_src, xy_dst : (E, 2) leg ends (metres).
    target_rad : (E,) target mean ``|pitch| + |roll|`` (rad), as the IMU reads it.
    use : (E,) bool, the legs with data (others only feel the smoothness term).
    noise_rad : sd of the tilt noise on each axis; ``E|x + noise|`` is modelled as
        ``sqrt(x**2 + (2/pi) noise**2)``.
    reach_m : the leg ends this far before the waypoint.
    smooth : weight of the Laplacian term (rad per metre of curvature).
    init : optional starting heights (warm start).
    seed : seeds the smooth random starting terrain (the fit is deterministic).
    dst : optional (E,) target node of each leg: fit the means over the used legs into each
        node instead of each leg (what a learner that moves every delay into a waypoint by
        the same amount can represent).
    grade : optional (E,) signed grade per leg, cost units (:func:`~spikenav.worlds.aldrich.grade.edge_grades`):
        the legs' mean pitch is fitted to ``scale * grade`` too (the scale, rad per cost unit,
        is free; ``grade_scale`` starts it with ``init``, else the grade's own terrain does).

    Returns
    -------
    heights : (rows + 2 MARGIN, cols + 2 MARGIN) array
    info : dict with the final cost, the fitted readings' r with the target (and ``grade_scale``, ``grade_r``).
    """
    ny, nx = grid_shape[0] + 2 * MARGIN, grid_shape[1] + 2 * MARGIN
    d = xy_dst - xy_src
    head = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    samples = leg_samples(xy_src[use], xy_dst[use], reach_m)
    P, R = _slope_operators(frame, (ny, nx), samples, head[use])
    E = int(use.sum())
    k = samples.shape[1]
    avg = sp.kron(sp.identity(E), np.full((1, k), 1.0 / k)).tocsr()
    Lap = _laplacian_grid(ny, nx)
    n_h = ny * nx
    eps2 = (2.0 / math.pi) * noise_rad**2
    tgt = np.asarray(target_rad, float)[use]
    G = _target_operator(dst, use)
    ridge = 1e-3

    # With a grade, the unknowns are the heights and, last, the scale (rad per cost unit).
    gr = None if grade is None else np.asarray(grade, float)[use]
    prob = _TiltProblem(P, R, avg, G, tgt, eps2, gr, smooth * Lap, ridge)
    AP, model = prob.AP, prob.model

    if gr is not None and init is None:
        init, grade_scale = _grade_start(AP, gr, float(np.mean(tgt)), smooth * Lap, ridge)
    if init is None:
        init = _random_start(ny, nx, float(np.mean(tgt)) * frame.spacing_m * 0.6, seed)
    x0: np.ndarray = np.asarray(init, float).ravel()
    if gr is not None:
        x0 = np.concatenate([x0, [float(grade_scale if grade_scale is not None else 0.03)]])
    x, cost, nfev = levenberg_marquardt(prob.fun, prob.jac, x0)
    z = x[:n_h].reshape(ny, nx)
    fitted = model(x[:n_h])[0]
    r = float(np.corrcoef(fitted, tgt)[0, 1]) if E > 2 else float("nan")
    extra = {}
    if gr is not None:
        extra = {"grade_scale": float(x[n_h]), "grade_r": float(np.corrcoef(AP @ x[:n_h], gr)[0, 1])}
    rmse = float(np.sqrt(np.mean((fitted - tgt) ** 2)))
    return z, {"cost": float(cost), "r": r, "nfev": int(nfev), "rmse_rad": rmse, **extra}
