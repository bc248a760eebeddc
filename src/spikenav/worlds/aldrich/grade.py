"""The Aldrich Park twin's grade: which way is uphill, read from the current the robot drew.

The authors' current costs depend on the direction of travel: legs toward one side of the
park drew about 1.8 cost units more than legs back (``docs/modelling.md``, "The authors'
training, recovered and replayed"), and an edge's current and its reverse's anticorrelate.
A scalar ground property (rolling resistance) cannot produce that; the grade can, and the
slope layer (``|pitch| + |roll|``) is blind to its sign. So the twin's terrain is fitted to
both: the slope magnitudes, and the signed grade this module reads from the current.

* :func:`grade_potential` - the current cost of each leg as ``a + g[dst] - g[src]`` (a
  potential on the waypoints, smooth over the graph), by sparse least squares: ``g`` is the
  height in cost units of current;
* :func:`edge_grades` - the grade of every edge that potential implies (cost units);
* :func:`current_band` - the twin's current band, derived from the scale the terrain fit
  found (radians of pitch per cost unit of current): a robot whose current rises by
  ``gain_A`` per unit of ``sin(pitch)`` reads one cost unit per ``gain_A * scale`` amperes.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import lsqr

__all__ = ["current_band", "edge_grades", "grade_potential"]

#: Weight of the potential's smoothness over the waypoint graph (cost units per edge).
POTENTIAL_SMOOTH = 0.3
#: A tiny ridge on the potential: it fixes the free constant (only differences are read).
_RIDGE = 1e-3


def grade_potential(
    src: np.ndarray, dst: np.ndarray, cost: np.ndarray, use: np.ndarray, n_nodes: int, smooth: float = POTENTIAL_SMOOTH
) -> tuple[float, np.ndarray]:
    """The intercept ``a`` and potential ``g`` (one per waypoint) with ``cost[e] ~ a + g[dst] - g[src]``.

    Parameters
    ----------
    src, dst : (E,) int arrays
        The edges' ends.
    cost : (E,) array
        The current cost of each edge (read only where ``use``).
    use : (E,) bool array
        The edges with data; the others feel only the smoothness term.
    n_nodes : int
        Number of waypoints.
    smooth : float
        Weight of ``g[i] - g[j]`` per undirected edge (a waypoint without data takes its
        neighbours' potential).

    Returns
    -------
    a : float
    g : (n_nodes,) array

    Examples
    --------
    A line of three waypoints, uphill toward the last: every leg up costs 2 more than a leg down.

    >>> import numpy as np
    >>> src, dst = np.array([0, 1, 1, 2]), np.array([1, 0, 2, 1])
    >>> a, g = grade_potential(src, dst, np.array([4.0, 2.0, 4.0, 2.0]), np.ones(4, bool), 3, smooth=0.0)
    >>> round(a, 3), np.round(np.diff(g), 3).tolist()
    (3.0, [1.0, 1.0])
    """
    src, dst = np.asarray(src, np.int64), np.asarray(dst, np.int64)
    e = np.where(np.asarray(use, bool))[0]
    k = len(e)
    rows = np.repeat(np.arange(k), 3)
    cols = np.stack([np.zeros(k, np.int64), 1 + dst[e], 1 + src[e]], 1).ravel()
    A = sp.csr_matrix((np.tile([1.0, 1.0, -1.0], k), (rows, cols)), shape=(k, n_nodes + 1))
    und = np.where(src < dst)[0]
    S = sp.csr_matrix(
        (
            np.tile([smooth, -smooth], len(und)),
            (np.repeat(np.arange(len(und)), 2), np.stack([1 + src[und], 1 + dst[und]], 1).ravel()),
        ),
        shape=(len(und), n_nodes + 1),
    )
    R = sp.csr_matrix(
        (np.full(n_nodes, _RIDGE), (np.arange(n_nodes), 1 + np.arange(n_nodes))), shape=(n_nodes, n_nodes + 1)
    )
    b = np.concatenate([np.asarray(cost, float)[e], np.zeros(len(und) + n_nodes)])
    x = lsqr(sp.vstack([A, S, R]).tocsr(), b, atol=1e-12, btol=1e-12, iter_lim=20000)[0]
    return float(x[0]), x[1:]


def edge_grades(potential: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """``potential[dst] - potential[src]`` per edge: the grade in cost units of current.

    >>> import numpy as np
    >>> edge_grades(np.array([0.0, 1.0, 2.5]), np.array([0, 2]), np.array([1, 1])).tolist()
    [1.0, -1.5]
    """
    g = np.asarray(potential, float)
    return g[np.asarray(dst, np.int64)] - g[np.asarray(src, np.int64)]


def current_band(low_A: float, scale_rad_per_cost: float, gain_A: float) -> tuple[float, float]:
    """The twin's current band (readings of costs 1 and 10) for a fitted grade scale.

    ``gain_A`` is the current per unit of ``sin(pitch)`` (weight / 2 / force per ampere: the
    reading is one side's driver current); ``low_A`` the reading of cost 1.

    >>> current_band(0.9, 0.03, 6.95)
    (0.9, 2.7765)
    """
    if not scale_rad_per_cost > 0:
        raise ValueError(f"the grade scale must be positive, got {scale_rad_per_cost!r}")
    return (float(low_A), round(float(low_A) + 9.0 * gain_A * scale_rad_per_cost, 12))
