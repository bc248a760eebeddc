"""Compiled pedestrians walking up and down the road."""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def init_pedestrians(peds, road_cum, speed_lo, speed_hi, lateral, rng):
    """Random pedestrians on the road: arc position, lateral offset, speed, direction."""
    L = road_cum[road_cum.shape[0] - 1]
    for p in range(peds.shape[0]):
        peds[p, 0] = rng.random() * L
        peds[p, 1] = (2.0 * rng.random() - 1.0) * lateral
        peds[p, 2] = speed_lo + (speed_hi - speed_lo) * rng.random()
        peds[p, 3] = 1.0 if rng.random() < 0.5 else -1.0


@njit(cache=True)
def move_pedestrians(peds, road, road_cum, dt, pxy):
    """Advance every pedestrian by ``dt`` (turning at the road's ends); positions into ``pxy``."""
    L = road_cum[road_cum.shape[0] - 1]
    nseg = road.shape[0] - 1
    for p in range(peds.shape[0]):
        s = peds[p, 0] + peds[p, 3] * peds[p, 2] * dt
        if s < 0.0:
            s = -s
            peds[p, 3] = 1.0
        elif s > L:
            s = 2.0 * L - s
            peds[p, 3] = -1.0
        peds[p, 0] = s
        j = 0
        while j < nseg - 1 and road_cum[j + 1] < s:
            j += 1
        seg = road_cum[j + 1] - road_cum[j]
        ux = (road[j + 1, 0] - road[j, 0]) / seg
        uy = (road[j + 1, 1] - road[j, 1]) / seg
        t = s - road_cum[j]
        pxy[p, 0] = road[j, 0] + t * ux - peds[p, 1] * uy
        pxy[p, 1] = road[j, 1] + t * uy + peds[p, 1] * ux
