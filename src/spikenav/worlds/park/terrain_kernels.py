"""Compiled terrain lookups: bilinear heights and nearest-cell surfaces."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def height(H, tg, x, y):
    """Bilinear height of the terrain grid ``H`` (``tg`` = x0, y0, 1/res) at (x, y), clamped at the border."""
    fx = (x - tg[0]) * tg[2]
    fy = (y - tg[1]) * tg[2]
    ny, nx = H.shape
    i = int(math.floor(fx))
    j = int(math.floor(fy))
    if i < 0:
        i, fx = 0, 0.0
    elif i > nx - 2:
        i, fx = nx - 2, float(nx - 1)
    if j < 0:
        j, fy = 0, 0.0
    elif j > ny - 2:
        j, fy = ny - 2, float(ny - 1)
    tx = fx - i
    ty = fy - j
    return (H[j, i] * (1.0 - tx) + H[j, i + 1] * tx) * (1.0 - ty) + (
        H[j + 1, i] * (1.0 - tx) + H[j + 1, i + 1] * tx
    ) * ty


@njit(cache=True)
def surface_at(S, tg, x, y):
    """Surface id of the nearest cell of the surface grid ``S``."""
    ny, nx = S.shape
    i = min(max(int(math.floor((x - tg[0]) * tg[2] + 0.5)), 0), nx - 1)
    j = min(max(int(math.floor((y - tg[1]) * tg[2] + 0.5)), 0), ny - 1)
    return S[j, i]


@njit(cache=True)
def heights_at(H, tg, xy):
    """Vectorised :func:`height` over an (n, 2) array."""
    out = np.empty(xy.shape[0])
    for k in range(xy.shape[0]):
        out[k] = height(H, tg, xy[k, 0], xy[k, 1])
    return out
