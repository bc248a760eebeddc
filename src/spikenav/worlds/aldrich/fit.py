"""Fitting the Aldrich Park twin to the authors' learned map: frame, fill, heights.

Pure numpy/scipy building blocks used by :func:`spikenav.worlds.aldrich.build.build_twin`:

* :class:`AffineFrame` - the least-squares affine map between grid ``(row, col)`` and local
  east/north metres of the 243 GPS waypoints;
* :func:`driven_edges` and :func:`harmonic_fill` - which edges the robot drove (a learned
  value that left the initial delay 1) and a smooth fill of the others;
* :class:`Heightfield` - node heights on the (margin-padded) grid, bilinear in grid
  coordinates; the heights are fitted in :mod:`spikenav.worlds.aldrich.terrain_fit`;
* the cells under the legs and the rolling resistance fitted to them:
  :mod:`spikenav.worlds.aldrich.resistance`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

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


def in_mean_operator(dst: np.ndarray, use: np.ndarray, n_nodes: int) -> sp.csr_matrix:
    """(n_nodes, E) averaging over the used edges into each node (zero rows where none)."""
    e = np.where(use)[0]
    cnt = np.bincount(dst[e], minlength=n_nodes).astype(float)
    return sp.csr_matrix((1.0 / cnt[dst[e]], (dst[e], e)), shape=(n_nodes, len(dst)))
