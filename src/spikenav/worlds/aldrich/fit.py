"""Fitting the Aldrich Park twin to the authors' learned map: frame, fill, terrain.

Pure numpy/scipy building blocks used by :func:`spikenav.worlds.aldrich.build.build_twin`:

* :class:`AffineFrame` - the least-squares affine map between grid ``(row, col)`` and local
  east/north metres of the 243 GPS waypoints;
* :func:`driven_edges` and :func:`harmonic_fill` - which edges the robot drove (a learned
  value that left the initial delay 1) and a smooth fill of the others;
* :class:`Heightfield` and :func:`fit_terrain` - node heights on the (margin-padded) grid,
  bilinear in grid coordinates, fitted by sparse nonlinear least squares
  (:func:`scipy.optimize.least_squares`, trust region on the dense Jacobian) so that the mean ``|pitch| +
  |roll|`` along each driven edge matches a target, with a Laplacian smoothness term that
  alone shapes the terrain where the robot never drove;
* the cells under the legs and the rolling resistance fitted to them:
  :mod:`spikenav.worlds.aldrich.resistance`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import lsqr

#: Grid cells of margin around the 17 x 17 grid in the height grid (terrain beyond the park).
MARGIN = 2
#: Samples per leg in the analytic slope model.
N_SAMPLES = 16


class AffineFrame:
    """Affine map grid ``(row, col)`` <-> local east/north metres, fitted to the waypoints.

    Parameters
    ----------
    A : (2, 3) array
        ``xy = A @ [row, col, 1]``.
    """

    def __init__(self, A: np.ndarray):
        self.A = np.asarray(A, dtype=np.float64).reshape(2, 3)
        self.L = self.A[:, :2]
        self.Linv = np.linalg.inv(self.L)
        self.t = self.A[:, 2]

    @classmethod
    def fit(cls, rowcol: np.ndarray, xy: np.ndarray) -> AffineFrame:
        """Least-squares affine fit of ``xy`` on ``rowcol``."""
        X = np.column_stack([np.asarray(rowcol, float), np.ones(len(rowcol))])
        coef, *_ = np.linalg.lstsq(X, np.asarray(xy, float), rcond=None)
        return cls(coef.T)

    @property
    def spacing_m(self) -> float:
        """Mean grid spacing (metres): the mean length of the row and column unit vectors."""
        return float(0.5 * (np.linalg.norm(self.L[:, 0]) + np.linalg.norm(self.L[:, 1])))

    @property
    def rotation_deg(self) -> float:
        """Counter-clockwise rotation of the grid's column axis from east (degrees)."""
        return float(math.degrees(math.atan2(self.L[1, 1], self.L[0, 1])))

    def to_xy(self, rc) -> np.ndarray:
        """(..., 2) grid (row, col), floats allowed -> (..., 2) east/north metres."""
        rc = np.asarray(rc, dtype=np.float64)
        return rc @ self.L.T + self.t

    def to_rc(self, xy) -> np.ndarray:
        """(..., 2) east/north metres -> (..., 2) grid (row, col)."""
        xy = np.asarray(xy, dtype=np.float64)
        return (xy - self.t) @ self.Linv.T


def driven_edges(values: dict[str, np.ndarray], initial: float = 1.0) -> np.ndarray:
    """Edges whose learned value left the initial delay in the current or the slope layer.

    Every waypoint entered gives a current and a slope reading, and a cost exactly equal to the
    initial delay (1.0) after a float update is practically impossible, so an edge still at 1.0
    in both layers was never updated: the robot never drove into it (or never with enough
    eligibility to move it). The authors' map has 1608 such driven edges of 1720.
    """
    cur = np.asarray(values["current"], float)
    slo = np.asarray(values["slope"], float)
    return ~(np.isclose(cur, initial, rtol=0, atol=1e-9) & np.isclose(slo, initial, rtol=0, atol=1e-9))


def node_means(dst: np.ndarray, values: np.ndarray, mask: np.ndarray, n_nodes: int) -> np.ndarray:
    """Per node, the mean of ``values`` over the masked edges into it (NaN where none)."""
    s = np.bincount(dst[mask], weights=values[mask], minlength=n_nodes)
    c = np.bincount(dst[mask], minlength=n_nodes)
    out = np.full(n_nodes, np.nan)
    out[c > 0] = s[c > 0] / c[c > 0]
    return out


def harmonic_fill(src: np.ndarray, dst: np.ndarray, node_values: np.ndarray) -> np.ndarray:
    """Fill the NaN entries of per-node values by harmonic interpolation over the graph.

    Each unknown node takes the mean of its neighbours (the discrete Laplace equation with the
    known nodes as boundary values), solved as one sparse linear system. A component with no
    known node gets the mean of the known values.
    """
    v = np.asarray(node_values, float).copy()
    n = len(v)
    known = np.isfinite(v)
    if known.all():
        return v
    if not known.any():
        return np.ones(n)
    W = sp.coo_matrix((np.ones(len(src)), (src, dst)), shape=(n, n)).tocsr()
    W = ((W + W.T) > 0).astype(float)
    deg = np.asarray(W.sum(1)).ravel()
    Lap = sp.diags(deg) - W
    u = np.where(~known)[0]
    k = np.where(known)[0]
    A = Lap[u][:, u].tocsc()
    b = -Lap[u][:, k] @ v[k]
    # A node without neighbours keeps the mean (regularise the diagonal a little).
    A = A + sp.identity(len(u), format="csc") * 1e-9
    rhs = b + 1e-9 * np.nanmean(v[k])
    from scipy.sparse.linalg import spsolve

    v[u] = spsolve(A, rhs)
    return v


# ---------------------------------------------------------------------- terrain
class Heightfield:
    """Terrain heights on the grid nodes (with a margin), bilinear in grid coordinates.

    Parameters
    ----------
    frame : AffineFrame
    heights : (rows + 2 * margin, cols + 2 * margin) array
        ``heights[r + margin, c + margin]`` is the height (m) at grid point ``(r, c)``.
    margin : int
    """

    def __init__(self, frame: AffineFrame, heights: np.ndarray, margin: int = MARGIN):
        self.frame = frame
        self.heights = np.asarray(heights, dtype=np.float64)
        self.margin = int(margin)

    def __call__(self, x, y) -> np.ndarray:
        """Height (m) at east/north positions (arrays broadcast; clamped at the grid border)."""
        xy = np.stack(np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float)), axis=-1)
        return _bilinear(self.heights, self.frame.to_rc(xy) + self.margin)


def _bilinear(H: np.ndarray, u: np.ndarray) -> np.ndarray:
    ny, nx = H.shape
    r = np.clip(u[..., 0], 0.0, ny - 1.0)
    c = np.clip(u[..., 1], 0.0, nx - 1.0)
    i = np.minimum(np.floor(r).astype(np.int64), ny - 2)
    j = np.minimum(np.floor(c).astype(np.int64), nx - 2)
    tr, tc = r - i, c - j
    return (H[i, j] * (1 - tc) + H[i, j + 1] * tc) * (1 - tr) + (H[i + 1, j] * (1 - tc) + H[i + 1, j + 1] * tc) * tr


def leg_samples(xy_src: np.ndarray, xy_dst: np.ndarray, reach_m: float, k: int = N_SAMPLES) -> np.ndarray:
    """(E, k, 2) points along each leg, from the start to ``reach_m`` before the waypoint."""
    d = xy_dst - xy_src
    L = np.linalg.norm(d, axis=1)
    t_end = np.clip(1.0 - reach_m / np.maximum(L, 1e-9), 0.05, 1.0)
    t = (np.arange(k) + 0.5) / k
    return xy_src[:, None, :] + (t[None, :] * t_end[:, None])[..., None] * d[:, None, :]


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


def in_mean_operator(dst: np.ndarray, use: np.ndarray, n_nodes: int) -> sp.csr_matrix:
    """(n_nodes, E) averaging over the used edges into each node (zero rows where none)."""
    e = np.where(use)[0]
    cnt = np.bincount(dst[e], minlength=n_nodes).astype(float)
    return sp.csr_matrix((1.0 / cnt[dst[e]], (dst[e], e)), shape=(n_nodes, len(dst)))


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
    grade : optional (E,) signed grade of each leg in cost units of current
        (:func:`spikenav.worlds.aldrich.grade.edge_grades`): the legs' mean signed pitch is
        fitted to ``scale * grade`` too, with the scale (rad per cost unit) a free parameter.
        It fixes the sign the magnitudes leave open; without ``init`` the fit starts from the
        terrain of the grade alone.
    grade_scale : the scale's starting value (with ``init``).

    Returns
    -------
    heights : (rows + 2 MARGIN, cols + 2 MARGIN) array
    info : dict with the final cost, the fitted readings and their Pearson r with the target;
        with ``grade``, also ``grade_scale`` and ``grade_r`` (fitted against given grades).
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

    def model(z):
        p = P @ z
        q = R @ z
        sp_, sq = np.sqrt(p * p + eps2), np.sqrt(q * q + eps2)
        return avg @ (sp_ + sq), p / sp_, q / sq

    # With a grade, the unknowns are the heights and, last, the scale (rad per cost unit).
    gr = None if grade is None else np.asarray(grade, float)[use]
    AP = (avg @ P).tocsr()

    def fun(x):
        z = x[:n_h]
        m, _, _ = model(z)
        parts = [G @ (m - tgt)] + ([AP @ z - x[n_h] * gr] if gr is not None else [])
        return np.concatenate(parts + [smooth * (Lap @ z), ridge * z])

    def jac(x):
        _, dp, dq = model(x[:n_h])
        J = G @ (avg @ (sp.diags(dp) @ P + sp.diags(dq) @ R))
        if gr is None:
            return sp.vstack([J, smooth * Lap, ridge * sp.identity(n_h)]).tocsr()
        pad = lambda M: sp.hstack([M, sp.csr_matrix((M.shape[0], 1))])  # noqa: E731
        return sp.vstack(
            [pad(J), sp.hstack([AP, sp.csr_matrix(-gr[:, None])]), pad(smooth * Lap), pad(ridge * sp.identity(n_h))]
        ).tocsr()

    if gr is not None and init is None:
        # Start from the terrain of the grade alone, pitch about half the target tilt.
        s0 = 0.25 * float(np.mean(tgt)) / max(float(np.mean(np.abs(gr))), 1e-9)
        A0 = sp.vstack([AP, smooth * Lap, ridge * sp.identity(n_h)]).tocsr()
        init = lsqr(A0, np.concatenate([s0 * gr, np.zeros(2 * n_h)]), atol=1e-12, btol=1e-12, iter_lim=20000)[0]
        grade_scale = s0
    if init is None:
        init = _random_start(ny, nx, float(np.mean(tgt)) * frame.spacing_m * 0.6, seed)
    x0 = np.asarray(init, float).ravel()
    if gr is not None:
        x0 = np.concatenate([x0, [float(grade_scale if grade_scale is not None else 0.03)]])
    x, cost, nfev = levenberg_marquardt(fun, jac, x0)
    z = x[:n_h].reshape(ny, nx)
    fitted = model(x[:n_h])[0]
    r = float(np.corrcoef(fitted, tgt)[0, 1]) if E > 2 else float("nan")
    extra = {}
    if gr is not None:
        extra = {"grade_scale": float(x[n_h]), "grade_r": float(np.corrcoef(AP @ x[:n_h], gr)[0, 1])}
    rmse = float(np.sqrt(np.mean((fitted - tgt) ** 2)))
    return z, {"cost": float(cost), "r": r, "nfev": int(nfev), "rmse_rad": rmse, **extra}
