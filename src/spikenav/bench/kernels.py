"""Compiled all-pairs evaluation (Table II): every source's full wave, every path, its metrics."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from spikenav.swp._queue import bucket_mask as _bucket_mask
from spikenav.swp.event._kernels import event_full_wave


@njit(cache=True, parallel=True)
def _all_pairs(indptr, indices, delays, elen, values, rowcol, min_grid, mask, out_len, out_cost, out_delay, out_hops):
    n = indptr.shape[0] - 1
    for s in prange(n):
        t_first = np.empty(n, np.int64)
        parent = np.empty(n, np.int64)
        length = np.empty(n, np.float64)
        event_full_wave(indptr, indices, delays, 0, elen, s, mask, t_first, parent, length)
        for g in range(n):
            dist = max(abs(rowcol[s, 0] - rowcol[g, 0]), abs(rowcol[s, 1] - rowcol[g, 1]))
            if dist < min_grid or t_first[g] < 0:
                out_hops[s, g] = -1
                continue
            L = 0.0
            C = 0.0
            D = 0
            h = 0
            j = g
            while j != s:
                i = parent[j]
                k = indptr[i]
                while indices[k] != j:
                    k += 1
                L += elen[k]
                C += values[k]
                D += delays[k]
                h += 1
                j = i
            out_len[s, g] = L
            out_cost[s, g] = C
            out_delay[s, g] = D
            out_hops[s, g] = h


def all_pairs_metrics(indptr, indices, delays, elen, values, rowcol, min_grid: int = 2) -> dict:
    """SWP (causal readout) paths between all ordered pairs at grid distance >= ``min_grid``.

    Returns per-pair matrices (``hops < 0`` = pair not included) and the means: path length
    (sum of ``elen``, metres) and normalized cost (sum of ``values``).
    """
    indptr = np.ascontiguousarray(indptr, np.int64)
    indices = np.ascontiguousarray(indices, np.int64)
    delays = np.ascontiguousarray(delays, np.int64)
    n = len(indptr) - 1
    out_len = np.zeros((n, n))
    out_cost = np.zeros((n, n))
    out_delay = np.zeros((n, n), np.int64)
    out_hops = np.zeros((n, n), np.int64)
    _all_pairs(
        indptr,
        indices,
        delays,
        np.ascontiguousarray(elen, np.float64),
        np.ascontiguousarray(values, np.float64),
        np.ascontiguousarray(rowcol, np.int64),
        int(min_grid),
        _bucket_mask(int(delays.max()) if len(delays) else 1),
        out_len,
        out_cost,
        out_delay,
        out_hops,
    )
    ok = out_hops >= 0
    return {
        "pairs": int(ok.sum()),
        "mean_length_m": float(out_len[ok].mean()) if ok.any() else float("nan"),
        "mean_normalized_cost": float(out_cost[ok].mean()) if ok.any() else float("nan"),
        "length": out_len,
        "cost": out_cost,
        "delay": out_delay,
        "hops": out_hops,
    }
